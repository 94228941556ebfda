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
  Call(grpc::ServerContextBase* context, std::function<void()> close_queue, std::string runs);

  grpc::ServerContextBase* const context;
  const std::function<void()> close_queue;  // StreamQueue::Close of the call's queue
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
  void Cancel() {
    context->TryCancel();
    close_queue();
  }
};

class CallRegistry {
 public:
  /// stall_timeout [s] > 0: a call whose write has waited that long on the client's receive
  /// window, since the client last accepted a write, is cancelled; 0: never.
  /// max_free_heap [bytes] > 0: once the allocator holds more freed heap than this, it goes
  /// back to the system (checked at most once a second).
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
  /// Waits until no call is registered, or `deadline`; true when none is.
  bool WaitEmpty(std::chrono::steady_clock::time_point deadline) const;
  int size() const;
  /// Counts a call that ended (any call, also one refused before it streamed): once none is
  /// live, the memory it freed goes back to the system.
  void NoteCallEnded() { ++ended_calls_; }
  /// How often the process gave memory back to the system, once idle or once over
  /// max_free_heap (for tests and logs).
  int trims() const { return trims_.load(); }

 private:
  void Watch(std::stop_token stop);
  /// Runs `cancel` on each of `calls` (registered ones) with mu_ released: a cancel and its log
  /// line call out (gRPC, a queue's lock, spdlog). The calls stay registered meanwhile, since
  /// a Registration's end waits for it. `lock` holds mu_ on entry and on return.
  void CancelOffTheLock(std::unique_lock<std::mutex>& lock, const std::vector<Call*>& calls,
                        const std::function<void(Call&)>& cancel);
  /// malloc_trim when the allocator holds more than max_free_heap_ freed bytes; at most once
  /// per kFreeHeapCheck. Watchdog thread only, without mu_ held.
  void TrimIfMuchIsFree(std::chrono::steady_clock::time_point now);

  const double stall_timeout_;
  const std::int64_t max_free_heap_;
  std::chrono::steady_clock::time_point free_heap_checked_{};  // watchdog thread only
  mutable std::mutex mu_;  // guards calls_, abort_all_, ended_since_trim_, cancelling_
  mutable std::condition_variable_any cv_;  // a call ended, or a cancel off the lock finished
  std::set<Call*> calls_;
  int cancelling_{0};  // cancels in progress off the lock (CancelOffTheLock)
  bool abort_all_{false};       // guarded by mu_
  int ended_since_trim_{0};     // guarded by mu_
  std::atomic<int> trims_{0};
  std::atomic<std::uint64_t> ended_calls_{0};
  std::uint64_t ended_calls_at_trim_{0};  // watchdog thread only
  std::jthread watcher_;  // last: stopped first
};

}  // namespace armbench::server
