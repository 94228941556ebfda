// Requests parsed from bytes: a string that is not UTF-8 is named by its path.

#include "config/request_parsing.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <string>

#include "armbench/v1/armbench.pb.h"

namespace armbench::config {
namespace {

// The bytes of a request whose second segment's rho is `rho`: a placeholder of the same length
// is serialised and then patched in place (so the bytes are what a careless client sends).
std::string BytesWithRho(const std::string& rho) {
  v1::SimulateRequest r;
  r.set_preset("paper-arm3");
  auto* actuator = r.mutable_faults()->add_actuators();
  actuator->add_segments()->set_rho("1");
  auto* s = actuator->add_segments();
  s->set_rho(std::string(rho.size(), 'A'));  // same length as the bad text
  std::string bytes = r.SerializeAsString();
  const auto at = bytes.find(std::string(rho.size(), 'A'));
  if (at != std::string::npos) std::copy(rho.begin(), rho.end(), bytes.begin() + static_cast<std::ptrdiff_t>(at));
  return bytes;
}

TEST(RequestParsingTest, ValidBytesParse) {
  v1::SimulateRequest request;
  ASSERT_TRUE(ParseRequest(BytesWithRho("0.5"), &request).ok());
  EXPECT_EQ(request.faults().actuators(0).segments(1).rho(), "0.5");
}

TEST(RequestParsingTest, InvalidUtf8IsNamedByItsPath) {
  v1::SimulateRequest request;
  const absl::Status s = ParseRequest(BytesWithRho("1+\xff\xfe"), &request);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(std::string(s.message()),
            "faults.actuators[0].segments[1].rho: must be valid UTF-8, byte 2 of 4 is not");
}

TEST(RequestParsingTest, ATruncatedUtf8SequenceIsNamedToo) {
  v1::SimulateRequest request;
  const absl::Status s = ParseRequest(BytesWithRho("t\xc3"), &request);  // half of "é"
  EXPECT_EQ(std::string(s.message()),
            "faults.actuators[0].segments[1].rho: must be valid UTF-8, byte 1 of 2 is not");
}

TEST(RequestParsingTest, BytesThatAreNoMessageAtAllSaySo) {
  v1::SimulateRequest request;
  const absl::Status s = ParseRequest(std::string("\xff\xff\xff\xff", 4), &request);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()),
              ::testing::HasSubstr("request: not a valid armbench.v1.SimulateRequest message"));
}

}  // namespace
}  // namespace armbench::config
