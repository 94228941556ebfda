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

namespace {

// At most one memory check (mallinfo2, or the idle trim) per this: a flood ends calls by the
// thousand a second, and a trim at each end would cost more than it frees.
constexpr auto kMemoryCheckSpacing = std::chrono::seconds(1);

std::int64_t StallTimeoutNs(double stall_timeout) {
  if (!(stall_timeout > 0)) return 0;
  // Capped at 30 years: nanoseconds in an int64 reach 292.
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::duration<double>(std::min(stall_timeout, 1e9)))
      .count();
}

std::chrono::steady_clock::time_point SteadyAt(std::int64_t ns) {
  return std::chrono::steady_clock::time_point(
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::nanoseconds(ns)));
}

}  // namespace

CallRegistry::CallRegistry(double stall_timeout, std::int64_t max_free_heap)
    : stall_timeout_(stall_timeout),
      stall_timeout_ns_(StallTimeoutNs(stall_timeout)),
      max_free_heap_(max_free_heap) {
  watcher_ = std::jthread([this](std::stop_token stop) { Watch(stop); });
}

CallRegistry::~CallRegistry() = default;

CallRegistry::Registration::Registration(CallRegistry& registry, Call& call)
    : registry_(registry), call_(call) {
  bool abort = false, earlier_stall = false;
  {
    std::lock_guard lock(registry_.mu_);
    registry_.calls_.insert(&call_);
    abort = registry_.abort_all_;  // registered after AbortAll went through the calls
    if (registry_.stall_timeout_ns_ > 0) {
      const std::int64_t now = NowNs();
      const std::int64_t stall_at = now + registry_.stall_timeout_ns_ - call_.WaitingNs(now);
      earlier_stall = stall_at < registry_.stall_check_at_ns_;
      if (earlier_stall) ++registry_.notices_;
    }
  }
  if (earlier_stall) registry_.watchdog_cv_.notify_all();
  if (abort) {
    call_.aborted = true;
    call_.Cancel();
  }
}

CallRegistry::Registration::~Registration() {
  bool idle = false;
  {
    std::unique_lock lock(registry_.mu_);
    // A cancel in progress (AbortAll, the watchdog) may still reach this call, off the lock.
    registry_.cv_.wait(lock, [this] { return registry_.cancelling_ == 0; });
    registry_.calls_.erase(&call_);
    ++registry_.ended_since_trim_;
    // The last live call's end arms the idle trim (unless a memory check is armed already).
    idle = registry_.calls_.empty() && !registry_.end_noted_.exchange(true);
    if (idle) ++registry_.notices_;
  }
  registry_.cv_.notify_all();
  if (idle) registry_.watchdog_cv_.notify_all();
}

void CallRegistry::NotifyWatchdog() {
  {
    // Under mu_: the watchdog reads what changed and goes to sleep atomically under it.
    std::lock_guard lock(mu_);
    ++notices_;
  }
  watchdog_cv_.notify_all();
}

bool CallRegistry::WaitForWatchdog(const std::function<bool()>& done,
                                   std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mu_);
  return cv_.wait_until(lock, deadline, done);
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
// mallinfo2 (every arena's bins: microseconds to a few milliseconds) runs at most once a second,
// while calls end or the heap still moves, and malloc_trim only when it pays.
bool CallRegistry::TrimIfMuchIsFree(bool trimmed) {
  struct mallinfo2 heap = mallinfo2();
  if (!trimmed && static_cast<std::int64_t>(heap.fordblks) > max_free_heap_) {
    malloc_trim(0);
    ++trims_;
    spdlog::debug("gave freed memory back to the system: {} MiB of the heap were free "
                  "(--max-free-heap {} MiB)",
                  heap.fordblks >> 20, max_free_heap_ >> 20);
    heap = mallinfo2();  // what the next look compares with: the heap as the trim left it
  }
  // The calls gRPC ends itself (one reset before its request arrived, a health check) reach no
  // code of ours: their pile may still be alive at the look the last call of ours armed, and
  // freed only after it. So while the heap moves by more than the bound between looks, another
  // look is due; once it is still, none is.
  const auto moved = [this](std::size_t now, std::size_t before) {
    return static_cast<std::int64_t>(now > before ? now - before : before - now) > max_free_heap_;
  };
  const bool moving = heap_seen_ && (moved(heap.uordblks, heap_in_use_) ||
                                     moved(heap.fordblks, heap_free_));
  spdlog::debug("memory check: {} MiB of the heap in use, {} MiB free{}", heap.uordblks >> 20,
                heap.fordblks >> 20, moving ? " (moved: looked at again in a second)" : "");
  heap_seen_ = true;
  heap_in_use_ = heap.uordblks;
  heap_free_ = heap.fordblks;
  return moving;
}

void CallRegistry::CheckMemory(std::unique_lock<std::mutex>& lock) {
  // Before looking: an end from now on arms the next check.
  const bool after_ends = end_noted_.exchange(false);
  memory_checked_ = std::chrono::steady_clock::now();
  const std::uint64_t ended = ended_calls_.load();
  const bool idle = calls_.empty() && (ended_since_trim_ > 0 || ended != ended_calls_at_trim_);
  if (idle) {
    ended_since_trim_ = 0;
    ended_calls_at_trim_ = ended;
  }
  lock.unlock();
  if (idle) {
    malloc_trim(0);
    ++trims_;
  }
  const bool moving = max_free_heap_ > 0 && TrimIfMuchIsFree(idle);
  lock.lock();
  // What calls left may be freed after their ends (gRPC tears a call down after its OnDone, and
  // ends the calls it refuses itself without any code of ours): one more look after the ends'
  // last, and more while the heap moves.
  follow_up_ = max_free_heap_ > 0 && (after_ends || moving);
  ++memory_checks_;  // done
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
std::int64_t CallRegistry::CancelStalled(std::unique_lock<std::mutex>& lock) {
  if (stall_timeout_ns_ <= 0) return INT64_MAX;
  const std::int64_t now = NowNs();
  std::int64_t earliest = INT64_MAX;
  std::vector<Call*> stalled;
  for (Call* call : calls_) {
    if (call->stalled) continue;
    // A write in flight stalls at its own deadline; any other call at the earliest a timeout
    // from now (a write starting now). Writes begin and end lock-free, unseen here.
    const std::int64_t waiting = call->WaitingNs(now);
    if (waiting < stall_timeout_ns_) {
      earliest = std::min(earliest, now + stall_timeout_ns_ - waiting);
      continue;
    }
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
  return earliest;
}

// Every wake-up of this thread is a deadline with a reason, or a notice that one came earlier:
// - a call's earliest possible stall (CancelStalled);
// - the memory check, armed by a call's end (NoteCallEnded, the last live call's end) or as the
//   previous check's follow-up (after calls' ends, or the heap still moving: CheckMemory), and
//   held kMemoryCheckSpacing after the previous one:
//   once no call is live after some ended, the freed memory goes back to the system
//   (malloc_trim: a burst of calls otherwise leaves its peak resident for good); while calls end
//   (a flood), the freed heap is looked at (TrimIfMuchIsFree).
// With no call live, none ending and the heap still, it sleeps until a call registers or ends.
void CallRegistry::Watch(std::stop_token stop) {
  using Clock = std::chrono::steady_clock;
  std::unique_lock lock(mu_);
  std::uint64_t notices_seen = notices_;
  while (true) {
    std::int64_t stall_at = CancelStalled(lock);
    bool memory_due = end_noted_.load() || follow_up_;
    if (memory_due && Clock::now() >= memory_checked_ + kMemoryCheckSpacing) {
      CheckMemory(lock);
      // An end during the check armed the next one, or the check its follow-up.
      memory_due = end_noted_.load() || follow_up_;
      stall_at = CancelStalled(lock);  // calls came or went meanwhile (off the lock)
    }
    cv_.notify_all();  // WaitForWatchdog
    stall_check_at_ns_ = stall_at;
    Clock::time_point wake_at = Clock::time_point::max();
    if (stall_at != INT64_MAX) wake_at = SteadyAt(stall_at);
    if (memory_due) wake_at = std::min(wake_at, memory_checked_ + kMemoryCheckSpacing);
    // A notice that came while this pass ran off the lock is not lost: notices_ moved.
    const auto noticed = [&] { return notices_ != notices_seen; };
    const bool notified = wake_at == Clock::time_point::max()
                              ? watchdog_cv_.wait(lock, stop, noticed)
                              : watchdog_cv_.wait_until(lock, stop, wake_at, noticed);
    if (stop.stop_requested()) return;
    notices_seen = notices_;
    stall_check_at_ns_ = INT64_MAX;  // awake: any registration may bring an earlier stall
    // Counted before this pass's work: what a test waits for (a cancel) comes after its count.
    ++wakeups_;
    if (!notified) ++deadline_wakeups_;
  }
}

}  // namespace armbench::server
