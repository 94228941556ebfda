#pragma once
// The streaming calls in progress: what shutdown cancels or aborts, what the stall watchdog
// watches, and when the process gives freed memory back.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <set>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "grpcpp/server_context.h"

namespace armbench::server {

/// Steady clock [ns].
std::int64_t NowNs();

/// A streaming call in progress, as shutdown and the stall watchdog see it.
struct Call {
  /// `wake_runs`: wakes the call's runs that wait on its client (StreamQueue::NotifyProgress),
  /// so they see a shutdown's cancellation at once; none when empty.
  Call(grpc::ServerContextBase* context, std::function<void()> close_queue, std::string runs,
       std::function<void()> wake_runs = {});

  grpc::ServerContextBase* const context;
  const std::function<void()> close_queue;  // StreamQueue::Close of the call's queue
  const std::function<void()> wake_runs;    // StreamQueue::NotifyProgress of the call's queue
  const std::string runs;                   // the run ids, for logs
  // Progress: when the client last accepted a write (the stream's start before the first),
  // and when the write in flight began (a writer that had nothing to write is not stalled).
  std::atomic<std::int64_t> last_progress_ns;
  std::atomic<std::int64_t> write_started_ns{0};
  std::atomic<bool> writing{false};   // a write is in flight
  std::atomic<bool> stalled{false};   // cancelled by the stall watchdog
  std::atomic<double> stalled_for_s{0};  // how long it had made no progress then
  std::atomic<bool> aborted{false};   // cancelled by AbortAll

  /// Marks a write as begun / accepted by the client.
  void BeginWrite() {
    write_started_ns = NowNs();
    writing = true;
  }
  /// How long the stream has waited for its client [ns]: 0 without a write in flight, else
  /// since the later of the last accepted write and the current write's start.
  std::int64_t WaitingNs(std::int64_t now) const {
    if (!writing) return 0;
    return now - std::max(last_progress_ns.load(), write_started_ns.load());
  }
  void EndWrite() {
    last_progress_ns = NowNs();
    writing = false;
  }
  /// Thread-safe: TryCancel may be called from any thread; Close wakes a blocked Push().
  /// A call without a context (the registry's own tests, outside gRPC) only closes its queue.
  void Cancel() {
    if (context != nullptr) context->TryCancel();
    close_queue();
  }
};

class CallRegistry {
 public:
  /// stall_timeout [s] > 0: a call whose write has waited that long on the client's receive
  /// window, since the client last accepted a write, is cancelled; 0: never.
  /// max_free_heap [bytes] > 0: once the allocator holds more freed heap than this, it goes
  /// back to the system (checked at most once a second, only while calls end, once more after
  /// the last end, and on while the heap still moves by more than this between checks).
  CallRegistry(double stall_timeout, std::int64_t max_free_heap);
  ~CallRegistry();
  CallRegistry(const CallRegistry&) = delete;
  CallRegistry& operator=(const CallRegistry&) = delete;

  /// Keeps a Call registered for its scope. A call registered after AbortAll() is aborted at once.
  class Registration {
   public:
    Registration(CallRegistry& registry, Call& call);
    ~Registration();
    Registration(const Registration&) = delete;
    Registration& operator=(const Registration&) = delete;

   private:
    CallRegistry& registry_;
    Call& call_;
  };

  /// Every live call is cancelled outright and its queue closed; later ones as they register.
  void AbortAll();
  /// Every live call's waiting runs are woken (Call::wake_runs), off the lock: after
  /// ServingState::CancelAll, so a run parked on a slow client stops within one chunk.
  void WakeAll();
  /// Waits until no call is registered, or `deadline`; true when none is.
  bool WaitEmpty(std::chrono::steady_clock::time_point deadline) const;
  int size() const;
  /// Counts a call that ended (any call, also one refused before it streamed): once none is
  /// live, the memory it freed goes back to the system, and while calls end (a flood) the freed
  /// heap is looked at. Lock-free but for the first end after a memory check, which arms the
  /// next check (one notify per check at most).
  void NoteCallEnded() {
    ++ended_calls_;
    if (!end_noted_.load(std::memory_order_relaxed) && !end_noted_.exchange(true)) {
      NotifyWatchdog();
    }
  }
  /// How many calls ended so far (NoteCallEnded).
  std::uint64_t ended_calls() const { return ended_calls_.load(); }
  /// How often the process gave memory back to the system, once idle or once over
  /// max_free_heap (for tests and logs).
  int trims() const { return trims_.load(); }
  /// How often the memory was looked at (the idle trim or the free heap), for tests.
  int memory_checks() const { return memory_checks_.load(); }

  /// How often the watchdog thread woke (for tests): every wake-up is a deadline with a reason
  /// (a call's earliest possible stall, the next memory check) or a notice that one moved
  /// earlier (a call registered, the last live call ended, calls began ending again).
  struct Wakeups {
    int total{0};
    int at_deadline{0};  // of total: a deadline came, nothing had notified it
  };
  Wakeups wakeups() const { return {wakeups_.load(), deadline_wakeups_.load()}; }
  /// Waits until `done` holds, looked at as each pass of the watchdog ends (its work done: a
  /// trim counted, a stalled call cancelled), or `deadline`; true when it holds. `done` runs
  /// under the registry's lock: it may read the counters (trims, wakeups), nothing that locks.
  bool WaitForWatchdog(const std::function<bool()>& done,
                       std::chrono::steady_clock::time_point deadline) const;

 private:
  void Watch(std::stop_token stop);
  /// Wakes the watchdog for a deadline earlier than the one it sleeps until.
  void NotifyWatchdog();
  /// The calls' earliest possible stall [ns, NowNs], cancelling those already stalled (off the
  /// lock); none (INT64_MAX) without a live call. `lock` holds mu_ on entry and on return.
  std::int64_t CancelStalled(std::unique_lock<std::mutex>& lock);
  /// The idle trim once no call is live, and the free-heap look (TrimIfMuchIsFree), arming its
  /// follow-up. Watchdog thread only; `lock` as above.
  void CheckMemory(std::unique_lock<std::mutex>& lock);
  /// Runs `cancel` on each of `calls` (registered ones) with mu_ released: a cancel and its log
  /// line call out (gRPC, a queue's lock, spdlog). The calls stay registered meanwhile, since
  /// a Registration's end waits for it. `lock` holds mu_ on entry and on return.
  void CancelOffTheLock(std::unique_lock<std::mutex>& lock, const std::vector<Call*>& calls,
                        const std::function<void(Call&)>& cancel);
  /// malloc_trim when the allocator holds more than max_free_heap_ freed bytes (unless
  /// `trimmed` just now); true when the heap in use or free moved by more than that since the
  /// previous look (another is due). Watchdog thread only, without mu_ held.
  bool TrimIfMuchIsFree(bool trimmed);

  const double stall_timeout_;
  const std::int64_t stall_timeout_ns_;  // 0: never
  const std::int64_t max_free_heap_;
  // guards calls_, abort_all_, ended_since_trim_, cancelling_, notices_, stall_check_at_ns_
  mutable std::mutex mu_;
  // a call ended, a cancel off the lock finished, a pass of the watchdog ended
  mutable std::condition_variable_any cv_;
  std::condition_variable_any watchdog_cv_;  // notices_ moved on
  std::set<Call*> calls_;
  int cancelling_{0};  // cancels in progress off the lock (CancelOffTheLock)
  bool abort_all_{false};
  int ended_since_trim_{0};
  std::uint64_t notices_{0};  // to the watchdog: a registration, the last live call's end, an end
  // The earliest stall the watchdog sleeps until [ns, NowNs]; INT64_MAX: none.
  std::int64_t stall_check_at_ns_{INT64_MAX};
  // A call ended since the last memory check: the next one is due (set by the ends, cleared by
  // the check).
  std::atomic<bool> end_noted_{false};
  std::chrono::steady_clock::time_point memory_checked_{};  // watchdog thread only
  bool follow_up_{false};  // watchdog thread only: the last check armed another (CheckMemory)
  // The heap as the last look saw it [bytes] (watchdog thread only).
  bool heap_seen_{false};
  std::size_t heap_in_use_{0}, heap_free_{0};
  std::atomic<int> memory_checks_{0};
  std::atomic<int> trims_{0};
  std::atomic<int> wakeups_{0}, deadline_wakeups_{0};
  std::atomic<std::uint64_t> ended_calls_{0};
  std::uint64_t ended_calls_at_trim_{0};  // watchdog thread only
  std::jthread watcher_;  // last: stopped first
};

}  // namespace armbench::server
