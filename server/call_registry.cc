#include "server/call_registry.h"

#include <malloc.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "spdlog/spdlog.h"

namespace armbench::server {

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

Call::Call(grpc::ServerContextBase* ctx, std::function<void()> close, std::string run_ids,
           std::function<void()> wake)
    : context(ctx), close_queue(std::move(close)), wake_runs(std::move(wake)),
      runs(std::move(run_ids)), last_progress_ns(NowNs()) {}

CallRegistry::CallRegistry(double stall_timeout, std::int64_t max_free_heap)
    : stall_timeout_(stall_timeout), max_free_heap_(max_free_heap) {
  watcher_ = std::jthread([this](std::stop_token stop) { Watch(stop); });
}

CallRegistry::~CallRegistry() = default;

CallRegistry::Registration::Registration(CallRegistry& registry, Call& call)
    : registry_(registry), call_(call) {
  bool abort = false;
  {
    std::lock_guard lock(registry_.mu_);
    registry_.calls_.insert(&call_);
    abort = registry_.abort_all_;  // registered after AbortAll went through the calls
  }
  if (abort) {
    call_.aborted = true;
    call_.Cancel();
  }
}

CallRegistry::Registration::~Registration() {
  {
    std::unique_lock lock(registry_.mu_);
    // A cancel in progress (AbortAll, the watchdog) may still reach this call, off the lock.
    registry_.cv_.wait(lock, [this] { return registry_.cancelling_ == 0; });
    registry_.calls_.erase(&call_);
    ++registry_.ended_since_trim_;
  }
  registry_.cv_.notify_all();
}

void CallRegistry::CancelOffTheLock(std::unique_lock<std::mutex>& lock,
                                    const std::vector<Call*>& calls,
                                    const std::function<void(Call&)>& cancel) {
  if (calls.empty()) return;
  ++cancelling_;  // the calls stay registered (alive) until it drops
  lock.unlock();
  for (Call* call : calls) cancel(*call);
  lock.lock();
  --cancelling_;
  cv_.notify_all();
}

// A stream flood (one connection opening and resetting calls by the thousand) piles up gRPC's
// calls (about 15 KB each, its arenas) faster than the reactors finish them, and a call that
// ends is no moment to trim (another ends a microsecond later). Once the pile is gone, glibc keeps
// the freed heap resident (hundreds of MB held for under 1 MB in use), round after round. So the
// allocator's free bytes are what is watched: over --max-free-heap they go back to the system.
// mallinfo2 walks the arenas' bins (microseconds to a few milliseconds), so it runs at most once
// a second, and malloc_trim only when it pays.
void CallRegistry::TrimIfMuchIsFree(std::chrono::steady_clock::time_point now) {
  constexpr auto kFreeHeapCheck = std::chrono::seconds(1);
  if (max_free_heap_ <= 0 || now - free_heap_checked_ < kFreeHeapCheck) return;
  free_heap_checked_ = now;
  const struct mallinfo2 heap = mallinfo2();
  if (static_cast<std::int64_t>(heap.fordblks) <= max_free_heap_) return;
  malloc_trim(0);
  ++trims_;
  spdlog::debug("gave freed memory back to the system: {} MiB of the heap were free "
                "(--max-free-heap {} MiB)",
                heap.fordblks >> 20, max_free_heap_ >> 20);
}

void CallRegistry::AbortAll() {
  std::unique_lock lock(mu_);
  abort_all_ = true;
  const std::vector<Call*> calls(calls_.begin(), calls_.end());
  CancelOffTheLock(lock, calls, [](Call& call) {
    call.aborted = true;
    call.Cancel();
  });
}

void CallRegistry::WakeAll() {
  std::unique_lock lock(mu_);
  const std::vector<Call*> calls(calls_.begin(), calls_.end());
  CancelOffTheLock(lock, calls, [](Call& call) {
    if (call.wake_runs) call.wake_runs();
  });
}

bool CallRegistry::WaitEmpty(std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mu_);
  return cv_.wait_until(lock, deadline, [this] { return calls_.empty(); });
}

int CallRegistry::size() const {
  std::lock_guard lock(mu_);
  return static_cast<int>(calls_.size());
}

// The stall watchdog: a call whose write has waited --stall-timeout on the client's HTTP/2
// receive window (no window update arrived meanwhile) is cancelled, which frees its run. The
// clock is progress, not a per-message budget: every window update that lets a write complete
// resets it. A gRPC client sends the update for what its application has read with its next
// write of any kind, and the server's keepalive pings (every stall timeout / 4, PingInterval)
// make it write, so a slow but steady reader resets the clock with the messages it takes. What
// the log and the status say is only what the server saw: the window stayed closed.
//
// Also, once no call is live after some ended, or once the allocator holds more than
// --max-free-heap of freed memory (TrimIfMuchIsFree), the free memory goes back to the system
// (malloc_trim): a burst of calls otherwise leaves its peak resident for good.
void CallRegistry::Watch(std::stop_token stop) {
  const bool watch_stalls = stall_timeout_ > 0;
  // (Capped at 30 years: nanoseconds in an int64 reach 292.)
  const auto timeout = std::chrono::duration<double>(std::min(stall_timeout_, 1e9));
  const std::int64_t timeout_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
  // Checked a few times per timeout: a stall is caught at most a quarter late.
  const auto period =
      watch_stalls
          ? std::clamp<std::chrono::steady_clock::duration>(
                std::chrono::duration_cast<std::chrono::steady_clock::duration>(timeout / 4),
                std::chrono::milliseconds(10), std::chrono::seconds(1))
          : std::chrono::steady_clock::duration(std::chrono::seconds(1));
  std::unique_lock lock(mu_);
  while (!stop.stop_requested()) {
    cv_.wait_for(lock, stop, period, [] { return false; });
    lock.unlock();
    TrimIfMuchIsFree(std::chrono::steady_clock::now());
    lock.lock();
    const std::uint64_t ended = ended_calls_.load();
    if (calls_.empty() && (ended_since_trim_ > 0 || ended != ended_calls_at_trim_)) {
      ended_since_trim_ = 0;
      ended_calls_at_trim_ = ended;
      lock.unlock();
      malloc_trim(0);
      ++trims_;
      lock.lock();
      continue;
    }
    if (!watch_stalls) continue;
    const std::int64_t now = NowNs();
    std::vector<Call*> stalled;
    for (Call* call : calls_) {
      if (call->stalled) continue;
      const std::int64_t waiting = call->WaitingNs(now);
      if (waiting < timeout_ns) continue;
      call->stalled_for_s = static_cast<double>(waiting) * 1e-9;
      call->stalled = true;
      stalled.push_back(call);
    }
    CancelOffTheLock(lock, stalled, [this, now](Call& call) {
      spdlog::warn("call of run(s) {} stalled: the client's HTTP/2 receive window stayed "
                   "closed for {:.1f} s (a write waited that long for a window update; last "
                   "accepted write {:.1f} s ago; --stall-timeout {} s): cancelling it",
                   call.runs, call.stalled_for_s.load(),
                   static_cast<double>(now - call.last_progress_ns.load()) * 1e-9,
                   stall_timeout_);
      call.Cancel();
    });
  }
}

}  // namespace armbench::server
