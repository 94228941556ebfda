#pragma once
// What the units of the service's calls share (server/run_stream.cc, server/sweep_call.cc,
// server/stability_call.cc, server/control_call.cc), beyond the one
// mechanism they all use: live calls and the stall watchdog (server/call_registry.h: Call,
// CallRegistry::Registration, NowNs), statuses (server/status.h: Error, ToGrpc, Unavailable),
// request bounds (server/request_limits.h) and run headers (server/run_header.h).

#include <exception>
#include <mutex>
#include <string>
#include <type_traits>
#include <typeinfo>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/call_registry.h"
#include "server/connection_quota.h"
#include "server/request_limits.h"
#include "server/run_header.h"
#include "server/worker_pool.h"
#include "server/status.h"
#include "spdlog/spdlog.h"

namespace armbench::server {

/// How often a run without chunks (summary_only, sparse decimation) polls for cancellation.
inline constexpr int kPollSteps = 1000;

/// The RESOURCE_EXHAUSTED of a call the pool cannot admit now.
inline grpc::Status Busy(const WorkerPool& pool, const std::string& needs) {
  return Error(grpc::StatusCode::RESOURCE_EXHAUSTED,
               absl::StrCat("server busy: ", pool.pending(), " runs admitted (--workers ",
                            pool.workers(), ", --max-queue ", pool.max_queue(), "); ", needs,
                            ", retry later"));
}

/// The RESOURCE_EXHAUSTED of a call whose connection holds its share of the pool already.
inline grpc::Status BusyConnection(const ConnectionQuota& quota, const std::string& connection,
                                   const WorkerPool& pool, int needs) {
  return Error(grpc::StatusCode::RESOURCE_EXHAUSTED,
               absl::StrCat("server busy for this connection: it holds ", quota.held(connection),
                            " runs, at most ", quota.per_connection(), " once it holds any (--workers ",
                            pool.workers(), " + --max-queue-per-connection ",
                            quota.per_connection() - pool.workers(), "); this call needs ", needs,
                            ", retry later"));
}

/// The first failure inside any of a call's runs, for the call's INTERNAL status; later ones are
/// dropped (thread-safe).
class FirstFailure {
 public:
  /// Keeps `failure` if it is the first (an OK status is no failure and is ignored).
  void Set(absl::Status failure) {
    if (failure.ok()) return;
    std::lock_guard lock(mu_);
    if (failure_.ok()) failure_ = std::move(failure);
  }
  /// The first failure; OK when there was none.
  absl::Status Get() const {
    std::lock_guard lock(mu_);
    return failure_;
  }

 private:
  mutable std::mutex mu_;  // guards failure_
  absl::Status failure_;
};

/// Runs `body` (a run, on whatever thread runs it; it returns void or an absl::Status) and
/// contains its failure, a thrown exception or a returned error: the failure is logged and
/// returned as INTERNAL "run ID failed inside the server: WHAT" (the call's status). OK when
/// the body succeeded.
template <class Body>
absl::Status Contained(const std::string& run_id, Body&& body) {
  const auto failed = [&run_id](absl::string_view what) {
    return absl::InternalError(absl::StrCat("run ", run_id, " failed inside the server: ", what));
  };
  try {
    if constexpr (std::is_void_v<std::invoke_result_t<Body>>) {
      body();
      return absl::OkStatus();
    } else {
      const absl::Status status = body();
      if (status.ok()) return status;
      spdlog::error("run {} failed: {}", run_id, status.ToString());
      return failed(status.message());
    }
  } catch (const std::exception& e) {
    spdlog::error("run {} failed: {}: {}", run_id, typeid(e).name(), e.what());
    return failed(e.what());
  } catch (...) {
    spdlog::error("run {} failed: a non-standard exception", run_id);
    return failed("a non-standard exception");
  }
}

}  // namespace armbench::server
