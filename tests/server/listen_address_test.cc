// --listen values: what gRPC would have misread (a missing port as 443, ports modulo 65536, an
// empty address as "serve nothing") is refused with the reason.

#include "server/listen_address.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace armbench::server {
namespace {

using ::testing::HasSubstr;

TEST(ListenAddressTest, AcceptsHostPortAndBracketedIpv6) {
  auto a = ParseListenAddress("127.0.0.1:50051");
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->host, "127.0.0.1");
  EXPECT_EQ(a->port, 50051);
  EXPECT_TRUE(a->IsLoopback());
  EXPECT_EQ(a->ToString(), "127.0.0.1:50051");
  auto v6 = ParseListenAddress("[::1]:0");
  ASSERT_TRUE(v6.ok()) << v6.status();
  EXPECT_EQ(v6->host, "[::1]");
  EXPECT_EQ(v6->port, 0);
  EXPECT_TRUE(v6->IsLoopback());
  auto any = ParseListenAddress("0.0.0.0:65535");
  ASSERT_TRUE(any.ok()) << any.status();
  EXPECT_FALSE(any->IsLoopback());
}

TEST(ListenAddressTest, RefusesWhatGrpcWouldMisread) {
  const std::pair<const char*, const char*> bad[] = {
      {"", "(empty)"},
      {"127.0.0.1", "(no port)"},
      {"127.0.0.1:", "(no port)"},
      {"127.0.0.1:99999", "0..65535"},     // gRPC: 34463
      {"127.0.0.1:65536", "0..65535"},     // gRPC: 0
      {"127.0.0.1:123456789", "0..65535"},
      {"127.0.0.1:-1", "decimal number"},
      {"127.0.0.1:http", "decimal number"},
      {"127.0.0.1: 80", "decimal number"},
      {":50051", "no host"},
      {"::1:50051", "brackets"},
      {"[::1:50051", "unclosed"},
  };
  for (const auto& [text, why] : bad) {
    auto parsed = ParseListenAddress(text);
    ASSERT_FALSE(parsed.ok()) << text;
    EXPECT_EQ(parsed.status().code(), absl::StatusCode::kInvalidArgument) << text;
    EXPECT_THAT(std::string(parsed.status().message()), HasSubstr("must be host:port"));
    EXPECT_THAT(std::string(parsed.status().message()), HasSubstr(why)) << text;
  }
}

}  // namespace
}  // namespace armbench::server
