// The registry of live calls: registration, the stall watchdog's deadlines, and memory given
// back once the server is idle or while calls end.

#include "server/call_registry.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <functional>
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

std::chrono::steady_clock::time_point In(double seconds) {
  return std::chrono::steady_clock::now() +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(
             std::chrono::duration<double>(seconds));
}

TEST(CallRegistryTest, GivesMemoryBackOnceNoCallIsLive) {
  CallRegistry registry(0.0, 0);
  grpc::ServerContext context;
  Call call(&context, [] {}, "r000001");
  { const CallRegistry::Registration registration(registry, call); }
  // The last live call's end arms the trim (bounded wait, no bound on speed is asserted).
  EXPECT_TRUE(registry.WaitForWatchdog([&] { return registry.trims() > 0; }, In(30)));
  EXPECT_EQ(registry.trims(), 1);
}

// Idle, the watchdog thread sleeps: no periodic look for stalls nor at the heap. Over 2.5 s,
// which the former poll (every quarter of the stall timeout, else every second) woke 100 and
// 2 times, it does not wake once, with a stall timeout and without.
TEST(CallRegistryTest, NeverWakesWhileNoCallIsLiveNorEnds) {
  CallRegistry watching(0.1, std::int64_t{16} << 20);
  CallRegistry not_watching(0.0, std::int64_t{16} << 20);
  EXPECT_FALSE(not_watching.WaitForWatchdog(
      [&] { return not_watching.wakeups().total > 0 || watching.wakeups().total > 0; }, In(2.5)));
  EXPECT_EQ(not_watching.wakeups().total, 0);
  EXPECT_EQ(watching.wakeups().total, 0);
}

// Waits (bounded) until the watchdog has not woken for `quiet` seconds; false if it never
// settled within 30 s.
bool WaitUntilQuiet(const CallRegistry& registry, double quiet) {
  const auto give_up = In(30);
  while (std::chrono::steady_clock::now() < give_up) {
    const int seen = registry.wakeups().total;
    if (!registry.WaitForWatchdog([&] { return registry.wakeups().total > seen; }, In(quiet))) {
      return true;
    }
  }
  return false;
}

// Calls ending by the thousand (a flood) cost the watchdog one memory check per second at most:
// a wake-up for the first end after a check and one at the next check's deadline, one more for
// the follow-up after the last ends, and none once they stop.
TEST(CallRegistryTest, CallsEndingWakeTheWatchdogAtMostTwiceASecond) {
  CallRegistry registry(0.0, std::int64_t{16} << 20);
  const auto begun = std::chrono::steady_clock::now();
  for (int i = 0; i < 100'000; ++i) registry.NoteCallEnded();
  const double burst_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begun).count();
  // The check after the burst (the idle trim: no call is live) comes within a second of it.
  EXPECT_TRUE(registry.WaitForWatchdog([&] { return registry.trims() > 0; }, In(30)));
  // Nothing ends any more: the checks stop (2 s without a wake-up, twice the checks' spacing).
  EXPECT_TRUE(WaitUntilQuiet(registry, 2.0));
  const CallRegistry::Wakeups settled = registry.wakeups();
  EXPECT_LE(settled.total, 4 + 2 * static_cast<int>(burst_s)) << "burst of " << burst_s << " s";
  EXPECT_LE(settled.at_deadline, 2 + static_cast<int>(burst_s));
  EXPECT_LE(registry.memory_checks(), 3 + static_cast<int>(burst_s));
  EXPECT_GE(registry.trims(), 1);
  EXPECT_EQ(registry.ended_calls(), 100'000u);
}

// Says when a Call's queue was closed (what the watchdog's cancel does without gRPC).
class ClosedSignal {
 public:
  std::function<void()> Closer() {
    return [this] {
      std::lock_guard lock(mu_);
      closed_ = true;
      cv_.notify_all();
    };
  }
  bool WaitUntil(std::chrono::steady_clock::time_point deadline) {
    std::unique_lock lock(mu_);
    return cv_.wait_until(lock, deadline, [this] { return closed_; });
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool closed_{false};
};

// A write in flight with no progress is cancelled at its deadline: the watchdog sleeps until
// exactly then (one wake-up at a deadline, where a poll every quarter of the timeout needed
// four), and not before (it had made no progress for the whole timeout).
TEST(CallRegistryTest, CancelsAStalledWriteAtItsDeadline) {
  constexpr double kStallTimeout = 0.3;
  CallRegistry registry(kStallTimeout, 0);
  ClosedSignal closed;
  Call call(nullptr, closed.Closer(), "r000001");
  call.BeginWrite();
  const std::int64_t write_started = call.write_started_ns;
  const CallRegistry::Registration registration(registry, call);
  ASSERT_TRUE(closed.WaitUntil(In(30)));
  EXPECT_TRUE(call.stalled);
  EXPECT_FALSE(call.aborted);
  EXPECT_GE(call.stalled_for_s, kStallTimeout);
  EXPECT_GE(NowNs() - write_started, static_cast<std::int64_t>(kStallTimeout * 1e9));
  // One wake-up at the deadline (none if the watchdog first ran only after it, on a starved
  // machine), besides the registration's notice.
  EXPECT_LE(registry.wakeups().at_deadline, 1);
  EXPECT_LE(registry.wakeups().total, 2);
}

// A call with no write in flight can stall at the earliest a timeout after it was last looked
// at; a write begun later is caught at its own deadline, not polled for: one wake-up at each.
TEST(CallRegistryTest, CancelsAWriteBegunLaterAtItsOwnDeadline) {
  constexpr double kStallTimeout = 1.0;
  CallRegistry registry(kStallTimeout, 0);
  ClosedSignal closed;
  Call call(nullptr, closed.Closer(), "r000001");
  const CallRegistry::Registration registration(registry, call);
  call.BeginWrite();  // no notice: a write begins lock-free
  const std::int64_t write_started = call.write_started_ns;
  ASSERT_TRUE(closed.WaitUntil(In(30)));
  EXPECT_TRUE(call.stalled);
  EXPECT_GE(NowNs() - write_started, static_cast<std::int64_t>(kStallTimeout * 1e9));
  // The registration's earliest stall (the write had not begun when it was looked at), then
  // the write's own; one only when the watchdog first looked after the write had begun.
  EXPECT_LE(registry.wakeups().at_deadline, 2);
  EXPECT_LE(registry.wakeups().total, 3);
}

// Resident set size of this process [bytes].
std::int64_t ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  std::int64_t size = 0, resident = 0;
  statm >> size >> resident;
  return resident * sysconf(_SC_PAGESIZE);
}

// A stream flood frees hundreds of MB that the allocator keeps resident, while calls end but
// others stay live (no idle trim). Freed heap over the bound goes back to the system at the
// memory check a call's end arms, with a call live all along.
#if defined(__SANITIZE_ADDRESS__)
#define ARMBENCH_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ARMBENCH_TEST_ASAN 1
#endif
#endif

// 64 MiB of the heap in blocks below the mmap threshold, written to (resident).
constexpr std::size_t kBlock = 16 << 10, kBlocks = 4096;
std::vector<std::unique_ptr<char[]>> ResidentBlocks() {
  std::vector<std::unique_ptr<char[]>> blocks;
  for (std::size_t i = 0; i < kBlocks; ++i) {
    blocks.emplace_back(new char[kBlock]);
    std::memset(blocks.back().get(), 1, kBlock);
  }
  return blocks;
}

TEST(CallRegistryTest, GivesFreedHeapBackOnceOverItsBoundWhileCallsEnd) {
#ifdef ARMBENCH_TEST_ASAN
  GTEST_SKIP() << "AddressSanitizer's allocator is not glibc's: mallinfo2 and malloc_trim do "
                  "not apply";
#endif
  std::vector<std::unique_ptr<char[]>> blocks = ResidentBlocks();
  const std::int64_t resident_full = ResidentBytes();
  // Freed, except the last block: it pins the heap's top, so free() cannot shrink the heap
  // itself (as a flood's last live calls do).
  for (std::size_t i = 0; i + 1 < kBlocks; ++i) blocks[i].reset();
  CallRegistry registry(0.0, std::int64_t{16} << 20);
  grpc::ServerContext context;
  Call live(&context, [] {}, "r000001");
  const CallRegistry::Registration registration(registry, live);
  registry.NoteCallEnded();  // another call, refused before it streamed
  EXPECT_TRUE(registry.WaitForWatchdog([&] { return registry.trims() > 0; }, In(30)));
  EXPECT_GE(registry.trims(), 1);
  EXPECT_EQ(registry.size(), 1);
  EXPECT_LT(ResidentBytes(), resident_full - std::int64_t{32 << 20})
      << "the freed 64 MiB stayed resident";
}

// What is freed after the last call's end (gRPC tears calls down after their OnDone, and ends
// the calls it refuses itself without any code of ours) is looked at by the check's follow-up:
// 64 MiB freed just after the only check the ends armed still go back to the system, and then
// the watchdog falls quiet.
TEST(CallRegistryTest, GivesBackWhatIsFreedAfterTheLastCallEnded) {
#ifdef ARMBENCH_TEST_ASAN
  GTEST_SKIP() << "AddressSanitizer's allocator is not glibc's: mallinfo2 and malloc_trim do "
                  "not apply";
#endif
  std::vector<std::unique_ptr<char[]>> blocks = ResidentBlocks();
  CallRegistry registry(0.0, std::int64_t{16} << 20);
  grpc::ServerContext context;
  Call live(&context, [] {}, "r000001");
  const CallRegistry::Registration registration(registry, live);  // no idle trim
  registry.NoteCallEnded();
  ASSERT_TRUE(registry.WaitForWatchdog([&] { return registry.memory_checks() > 0; }, In(30)));
  const int trims_at_the_ends_check = registry.trims();
  const std::int64_t resident_full = ResidentBytes();
  for (std::size_t i = 0; i + 1 < kBlocks; ++i) blocks[i].reset();  // the last pins the top
  EXPECT_TRUE(registry.WaitForWatchdog(
      [&] { return registry.trims() > trims_at_the_ends_check; }, In(30)));
  EXPECT_LT(ResidentBytes(), resident_full - std::int64_t{32 << 20})
      << "the 64 MiB freed after the last end stayed resident";
  EXPECT_TRUE(WaitUntilQuiet(registry, 2.0));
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
