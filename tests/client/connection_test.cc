#include "client/connection.h"

#include <gtest/gtest.h>

namespace armbench::client {
namespace {

TEST(ChannelTarget, OneAddressAsGivenAListOfReplicasAsAnAddressList) {
  EXPECT_EQ(*ChannelTarget("127.0.0.1:50051"), "127.0.0.1:50051");
  // One DNS name: the resolver gives every address (a headless service's pods).
  EXPECT_EQ(*ChannelTarget("armbench.default.svc.cluster.local:50051"),
            "armbench.default.svc.cluster.local:50051");
  EXPECT_EQ(*ChannelTarget("127.0.0.1:5001,127.0.0.1:5002, 10.0.0.3:5003"),
            "ipv4:127.0.0.1:5001,127.0.0.1:5002,10.0.0.3:5003");
  EXPECT_EQ(*ChannelTarget("[::1]:5001,[::1]:5002"), "ipv6:[::1]:5001,[::1]:5002");
}

TEST(ChannelTarget, BadListsAreRefusedNamingTheFlag) {
  EXPECT_EQ(ChannelTarget("127.0.0.1").status().message(),
            "--server: expected host:port, got '127.0.0.1'");
  EXPECT_EQ(ChannelTarget("127.0.0.1:1,127.0.0.1:x").status().message(),
            "--server: expected host:port, got '127.0.0.1:x'");
  EXPECT_NE(ChannelTarget("a.example:1,b.example:2").status().message().find(
                "give one DNS name that resolves to every replica"),
            std::string::npos);
  EXPECT_FALSE(ChannelTarget("127.0.0.1:1,[::1]:2").ok());
  EXPECT_FALSE(ChannelTarget(",").ok());
}

}  // namespace
}  // namespace armbench::client
