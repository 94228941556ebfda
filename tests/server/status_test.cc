// Statuses: the code kept, the message capped at a character boundary.

#include "server/status.h"

#include <gtest/gtest.h>

namespace armbench::server {
namespace {

TEST(StatusTest, UnavailableSaysTheServerIsShuttingDown) {
  EXPECT_EQ(Unavailable().error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(Unavailable().error_message(), "armbench-server is shutting down");
}

TEST(StatusTest, ErrorCapsItsMessage) {
  const grpc::Status s = Error(grpc::StatusCode::RESOURCE_EXHAUSTED, std::string(5000, 'x'));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_LE(s.error_message().size(), kMaxStatusMessageBytes);
  EXPECT_EQ(CappedMessage("short"), "short");
}

}  // namespace
}  // namespace armbench::server
