// The registry of live calls: registration, and memory given back once the server is idle.

#include "server/call_registry.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace armbench::server {
namespace {

TEST(CallRegistryTest, CountsLiveCallsAndWaitsForThemToEnd) {
  CallRegistry registry(0.0);
  grpc::ServerContext context;
  Call call(&context, [] {}, "r000001");
  {
    const CallRegistry::Registration registration(registry, call);
    EXPECT_EQ(registry.size(), 1);
    EXPECT_FALSE(registry.WaitEmpty(std::chrono::steady_clock::now()));
  }
  EXPECT_EQ(registry.size(), 0);
  EXPECT_TRUE(registry.WaitEmpty(std::chrono::steady_clock::now()));
}

TEST(CallRegistryTest, GivesMemoryBackOnceNoCallIsLive) {
  CallRegistry registry(0.0);
  grpc::ServerContext context;
  Call call(&context, [] {}, "r000001");
  { const CallRegistry::Registration registration(registry, call); }
  // The watchdog looks once a second; give it a few (no bound on speed is asserted).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (registry.trims() == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(registry.trims(), 1);
}

TEST(CallRegistryTest, ProgressIsTheLastAcceptedWrite) {
  grpc::ServerContext context;
  Call call(&context, [] {}, "r000001");
  const std::int64_t start = call.last_progress_ns;
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  call.BeginWrite();
  EXPECT_TRUE(call.writing);
  EXPECT_EQ(call.last_progress_ns, start);  // a write begun is no progress
  call.EndWrite();
  EXPECT_FALSE(call.writing);
  EXPECT_GT(call.last_progress_ns, start);
}

}  // namespace
}  // namespace armbench::server
