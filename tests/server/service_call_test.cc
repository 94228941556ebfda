// What the calls share: a run's failure contained as a status, the first one kept.
#include "server/service_call.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>
#include <thread>
#include <vector>

namespace armbench::server {
namespace {

using ::testing::HasSubstr;

TEST(Contained, ABodyThatSucceedsIsOk) {
  int ran = 0;
  EXPECT_TRUE(Contained("r000001", [&] { ++ran; }).ok());
  EXPECT_TRUE(Contained("r000002", [&] {
                ++ran;
                return absl::OkStatus();
              }).ok());
  EXPECT_EQ(ran, 2);
}

TEST(Contained, AThrowIsTheRunsInternalFailureNamingIt) {
  const absl::Status thrown =
      Contained("r000007", [] { throw std::runtime_error("bad_alloc on a chunk"); });
  EXPECT_EQ(thrown.code(), absl::StatusCode::kInternal);
  EXPECT_EQ(thrown.message(), "run r000007 failed inside the server: bad_alloc on a chunk");
  const absl::Status odd = Contained("r000008", [] { throw 1; });
  EXPECT_EQ(odd.code(), absl::StatusCode::kInternal);
  EXPECT_THAT(odd.message(), HasSubstr("run r000008 failed inside the server: a non-standard"));
}

TEST(Contained, AReturnedErrorIsTheRunsInternalFailureWithItsMessage) {
  const absl::Status failed = Contained("proposed dt", [] {
    return absl::InvalidArgumentError("a validated run failed to build: k: must be > 0");
  });
  EXPECT_EQ(failed.code(), absl::StatusCode::kInternal);  // the server's, not the request's
  EXPECT_EQ(failed.message(),
            "run proposed dt failed inside the server: a validated run failed to build: k: must "
            "be > 0");
}

TEST(FirstFailure, KeepsTheFirstOfManyAndIgnoresOk) {
  FirstFailure first;
  EXPECT_TRUE(first.Get().ok());
  first.Set(absl::OkStatus());
  EXPECT_TRUE(first.Get().ok());
  first.Set(absl::InternalError("one"));
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&] { first.Set(absl::InternalError("later")); });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(first.Get(), absl::InternalError("one"));
}

}  // namespace
}  // namespace armbench::server
