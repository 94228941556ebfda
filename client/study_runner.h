#pragma once
// Runs a list of SweepRuns over one channel: small Sweep calls, a bounded number in flight, each
// retried (only its unanswered runs) when its server fails or refuses it for now. With several
// replicas behind the channel (round_robin, see client/connection.h) every call goes to the next
// replica, so the points spread over them and a replica that dies only costs a retry; no
// scheduling of our own. Results arrive in completion order; each names its point and variant.
//
// Reusable by anything that runs many summary-only requests (studies, suites, bisections).

#include <atomic>
#include <chrono>
#include <functional>
#include <vector>

#include "absl/status/status.h"
#include "armbench/v1/armbench.grpc.pb.h"

namespace armbench::client {

/// What a sweep did (updated while it runs).
struct SweepStats {
  std::atomic<int> calls{0};    ///< Sweep calls made, retries included
  std::atomic<int> retries{0};  ///< calls made again for runs a failed call left unanswered
};

struct SweepOptions {
  int concurrency{2};    ///< Sweep calls in flight, >= 1
  int runs_per_call{1};  ///< runs per Sweep call, >= 1
  int max_attempts{8};   ///< tries per call before the study fails
  std::chrono::milliseconds first_backoff{100};  ///< doubled per retry, at most 5 s
  /// Set (e.g. by SIGINT): no new call starts and the calls in flight are cancelled; what
  /// finished has been delivered. May be null.
  const std::atomic<bool>* interrupted{nullptr};
  SweepStats* stats{nullptr};  ///< may be null

  /// OK, or INVALID_ARGUMENT naming the first count below 1 ("runs_per_call: must be >= 1,
  /// got 0").
  absl::Status Validate() const;
};

/// Called once per finished run (never concurrently). An error stops the sweep.
using SweepResultFn = std::function<absl::Status(const v1::SweepResponse&)>;

/// OK when every run was answered; CANCELLED when interrupted; INVALID_ARGUMENT for `options`
/// out of their bounds (SweepOptions::Validate); else the first error that is not
/// worth a retry (INVALID_ARGUMENT of a bad point, a limit) or the last one after max_attempts.
/// A run whose summary says CANCELLED (its server shut down) counts as unanswered.
absl::Status RunSweep(v1::ArmBench::StubInterface& stub, const std::vector<v1::SweepRun>& runs,
                      const SweepOptions& options, const SweepResultFn& on_result);

/// True for the codes a retry (on another replica) can cure.
bool Retryable(grpc::StatusCode code);

}  // namespace armbench::client
