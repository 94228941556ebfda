#pragma once
// The server's bounds on a request's size and on a run's cost, checked before the expensive work
// they guard: the request walk before any resolution, the run bounds before admission and before
// a simulation is built.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "config/overrides.h"
#include "google/protobuf/message.h"
#include "scenarios/scenario.h"
#include "server/options.h"

namespace armbench::server {

/// Size bounds on one request, one place. Every repeated field of a request is bounded: those
/// not named here by `max_list_entries` (per-joint lists cannot be longer than the arm).
struct RequestLimits {
  int max_list_entries{64};           ///< any list without its own bound (links, q0, …)
  int max_segments_per_actuator{256}; ///< faults.actuators[i].segments
  int max_segments_total{1024};       ///< over all actuators of a request
  int max_stage_faults{256};          ///< faults.actuator_faults, faults.sensor_faults (each)
  int max_compare_runs{16};           ///< CompareRequest.runs, StabilityRequest.runs
  int max_sweep_runs{1024};           ///< SweepRequest.runs
  int max_set_entries{config::kMaxSetEntries};  ///< `set` of any request (config/overrides.h)
  std::size_t max_name_bytes{256};    ///< labels and preset names (tagged on every message)
  std::size_t max_total_text_bytes{64 << 10};  ///< every other string of the request, summed
  std::size_t max_urdf_bytes{std::size_t{1} << 20};  ///< scene.arm.urdf (not in the sum above)

  /// The limits implied by the server's options (--max-joints, --max-compare-runs,
  /// --max-sweep-runs).
  static RequestLimits FromOptions(const ServerOptions& options);
};

/// OK, or RESOURCE_EXHAUSTED naming the first field over its bound and the bound
/// ("faults.actuators[0].segments: must have <= 256 entries (server limit), got 100000").
/// Walks the message by reflection, so a field added later is bounded too. Linear in the
/// request's size and allocation-free apart from the error.
/// `prefix` goes in front of every path ("runs[3]." for one run of a Sweep, whose runs are
/// bounded one by one: each is a run of its own).
absl::Status CheckRequestSize(const google::protobuf::Message& request,
                              const RequestLimits& limits, const std::string& prefix = "");

/// `request` with its `set` entries applied (config/overrides.h): its size is checked before
/// (the entries are bounded before they are parsed) and after (what they added is bounded too).
/// Points at `request` itself when it has no entries, else at `*scratch`.
template <class Request>
absl::StatusOr<const Request*> WithSetsApplied(const Request& request,
                                               const RequestLimits& limits, Request* scratch,
                                               const std::string& prefix = "") {
  if (absl::Status s = CheckRequestSize(request, limits, prefix); !s.ok()) return s;
  if (request.set_size() == 0) return &request;
  *scratch = request;
  if (absl::Status s = config::ApplySets(scratch); !s.ok()) return s;
  if (absl::Status s = CheckRequestSize(*scratch, limits, prefix); !s.ok()) return s;
  return scratch;
}

/// A run's cost against the server's limits, from its resolved scenario alone (nothing built):
/// links, duration, steps (duration / dt), the control period's steps (control_period / dt)
/// and each delay's buffer (tau / dt, at most scenes::kMaxDelaySteps).
/// RESOURCE_EXHAUSTED naming the field, the bound and the flag that sets it.
absl::Status CheckRunCost(const scenarios::Scenario& scenario, const ServerOptions& options);

}  // namespace armbench::server
