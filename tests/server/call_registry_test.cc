// The registry of live calls: registration, and memory given back once the server is idle.

#include "server/call_registry.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <memory>
#include <thread>
#include <vector>

namespace armbench::server {
namespace {

TEST(CallRegistryTest, CountsLiveCallsAndWaitsForThemToEnd) {
  CallRegistry registry(0.0, 0);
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
  CallRegistry registry(0.0, 0);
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

// Resident set size of this process [bytes].
std::int64_t ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  std::int64_t size = 0, resident = 0;
  statm >> size >> resident;
  return resident * sysconf(_SC_PAGESIZE);
}

// A stream flood frees hundreds of MB that the allocator keeps resident, while no call of ours
// ends (gRPC refuses most of them itself). Freed heap over the bound goes back to the system
// without any call ending (a trim triggered only by a call's end would never run here, and the
// 64 MB would stay resident).
#if defined(__SANITIZE_ADDRESS__)
#define ARMBENCH_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ARMBENCH_TEST_ASAN 1
#endif
#endif

TEST(CallRegistryTest, GivesFreedHeapBackOnceOverItsBoundWithoutAnyCallEnding) {
#ifdef ARMBENCH_TEST_ASAN
  GTEST_SKIP() << "AddressSanitizer's allocator is not glibc's: mallinfo2 and malloc_trim do "
                  "not apply";
#endif
  constexpr std::size_t kBlock = 16 << 10, kBlocks = 4096;  // 64 MiB, below the mmap threshold
  std::vector<std::unique_ptr<char[]>> blocks;
  for (std::size_t i = 0; i < kBlocks; ++i) {
    blocks.emplace_back(new char[kBlock]);
    std::memset(blocks.back().get(), 1, kBlock);  // resident
  }
  const std::int64_t resident_full = ResidentBytes();
  // Freed, except the last block: it pins the heap's top, so free() cannot shrink the heap
  // itself (as a flood's last live calls do).
  for (std::size_t i = 0; i + 1 < kBlocks; ++i) blocks[i].reset();
  CallRegistry registry(0.0, std::int64_t{16} << 20);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (registry.trims() == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_GE(registry.trims(), 1);
  EXPECT_LT(ResidentBytes(), resident_full - std::int64_t{32 << 20})
      << "the freed 64 MiB stayed resident";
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
