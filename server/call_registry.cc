#include "server/call_registry.h"

#include <malloc.h>

#include <algorithm>
#include <utility>

#include "spdlog/spdlog.h"

namespace armbench::server {

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

Call::Call(grpc::ServerContext* ctx, std::function<void()> close, std::string run_ids)
    : context(ctx), close_queue(std::move(close)), runs(std::move(run_ids)),
      last_progress_ns(NowNs()) {}

CallRegistry::CallRegistry(double stall_timeout) : stall_timeout_(stall_timeout) {
  watcher_ = std::jthread([this](std::stop_token stop) { Watch(stop); });
}

CallRegistry::~CallRegistry() = default;

CallRegistry::Registration::Registration(CallRegistry& registry, Call& call)
    : registry_(registry), call_(call) {
  std::lock_guard lock(registry_.mu_);
  registry_.calls_.insert(&call_);
  if (registry_.abort_all_) {  // registered after AbortAll went through the calls
    call_.aborted = true;
    call_.Cancel();
  }
}

CallRegistry::Registration::~Registration() {
  {
    std::lock_guard lock(registry_.mu_);
    registry_.calls_.erase(&call_);
    ++registry_.ended_since_trim_;
  }
  registry_.cv_.notify_all();
}

void CallRegistry::AbortAll() {
  std::lock_guard lock(mu_);
  abort_all_ = true;
  for (Call* call : calls_) {
    call->aborted = true;
    call->Cancel();
  }
}

bool CallRegistry::WaitEmpty(std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mu_);
  return cv_.wait_until(lock, deadline, [this] { return calls_.empty(); });
}

int CallRegistry::size() const {
  std::lock_guard lock(mu_);
  return static_cast<int>(calls_.size());
}

// The stall watchdog: a call whose write is waiting and whose client has accepted nothing for
// --stall-timeout (HTTP/2 flow control holds the write: the client stopped reading) is
// cancelled, which frees its run. The clock is progress, not a per-message budget: a slow but
// steady reader resets it with every message it takes.
//
// Also, once no call is live after some ended, the allocator's free memory goes back to the
// system (malloc_trim): a burst of calls otherwise leaves its peak resident for good.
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
    for (Call* call : calls_) {
      if (call->stalled) continue;
      const std::int64_t waiting = call->WaitingNs(now);
      if (waiting < timeout_ns) continue;
      call->stalled_for_s = static_cast<double>(waiting) * 1e-9;
      call->stalled = true;
      spdlog::warn("call of run(s) {} stalled: a write has waited {:.1f} s for HTTP/2 flow "
                   "control (its client took no data the server could see; last accepted "
                   "write {:.1f} s ago; --stall-timeout {} s): cancelling it",
                   call->runs, call->stalled_for_s.load(),
                   static_cast<double>(now - call->last_progress_ns.load()) * 1e-9,
                   stall_timeout_);
      call->Cancel();
    }
  }
}

}  // namespace armbench::server
