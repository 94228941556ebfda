#pragma once
// The pieces of Service that its calls share (server/service.cc, server/sweep_call.cc, server/control_call.cc): a live
// call as shutdown and the stall watchdog see it, its registration, a validated run.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "server/service.h"
#include "sim/simulation.h"

namespace armbench::server {

/// How often a run without chunks (summary_only, sparse decimation) polls for cancellation.
inline constexpr int kPollSteps = 1000;

/// The status of a call refused or ended by shutdown.
inline grpc::Status Unavailable() {
  return grpc::Status(grpc::StatusCode::UNAVAILABLE, "armbench-server is shutting down");
}

/// The steady clock [ns].
inline std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// A streaming call in progress, as CancelAll/AbortAll and the stall watchdog see it.
struct Service::Call {
  grpc::ServerContext* context;
  std::function<void()> close_queue;  // StreamQueue::Close of the call's queue
  std::string runs;                   // the run ids, for logs
  // When the write in flight began (steady clock [ns]); 0 while no write is in flight.
  std::atomic<std::int64_t> write_since{0};
  std::atomic<bool> stalled{false};   // cancelled by the stall watchdog
  std::atomic<bool> aborted{false};   // cancelled by AbortAll

  // Thread-safe: TryCancel may be called from any thread; Close wakes a blocked Push().
  void Cancel() {
    context->TryCancel();
    close_queue();
  }
};

// Keeps a Call in the registry for the scope of Stream().
class Service::Registration {
 public:
  Registration(Service& service, Call& call) : service_(service), call_(call) {
    std::lock_guard lock(service_.calls_mu_);
    service_.calls_.insert(&call_);
    if (service_.abort_all_) {  // registered after AbortAll went through the calls
      call_.aborted = true;
      call_.Cancel();
    }
  }
  ~Registration() {
    {
      std::lock_guard lock(service_.calls_mu_);
      service_.calls_.erase(&call_);
    }
    service_.calls_cv_.notify_all();
  }
  Registration(const Registration&) = delete;
  Registration& operator=(const Registration&) = delete;

 private:
  Service& service_;
  Call& call_;
};

struct Service::Job {
  std::string run_id;
  std::string label;
  std::unique_ptr<sim::Simulation> sim;
  v1::RunHeader header;
  int chunk_samples{kDefaultChunkSamples};
};

}  // namespace armbench::server
