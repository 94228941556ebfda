#pragma once
// proto (armbench.v1) ↔ library (scenes::Scenario, sim::RunResult) translation.
//
// A request starts from a preset (or the library defaults) and overrides what it sets; field
// errors name the request's field path ("controller.proposed.k: must be > 0, got -1"). The
// library's own messages already use the same paths (the proto mirrors its names), except for
// the nesting the proto adds (RequestFieldPath()).

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "controllers/config.h"
#include "scenes/scenario.h"
#include "sim/simulation.h"

namespace armbench::server {

/// Samples per SampleChunk when the request does not say.
inline constexpr int kDefaultChunkSamples = 1000;

/// What a request resolves to: the scenario to run and the chunk size asked for.
struct ResolvedRun {
  scenes::Scenario scenario;
  int chunk_samples{kDefaultChunkSamples};
};

/// Starts from `preset` (empty: the library defaults) and applies every field the overrides set.
absl::StatusOr<ResolvedRun> ResolveScenario(std::string_view preset, const v1::Scene& scene,
                                            const v1::FaultScenario& faults,
                                            const v1::Reference& reference,
                                            const v1::RunOptions& options);

/// True when the Controller's oneof is set.
bool HasController(const v1::Controller& controller);

/// Selects the controller of the oneof (unset: keeps the scenario's) and applies its parameter
/// overrides onto the scenario's tuning of it. Errors name "<prefix>controller.<name>.<field>".
absl::Status ApplyController(const v1::Controller& controller, absl::string_view prefix,
                             scenes::Scenario* scenario);

/// The scenario with every field set (the controller run and its parameters included).
v1::Scenario ScenarioToProto(const scenes::Scenario& scenario, int chunk_samples);
/// One controller's parameters from a set, every field set.
v1::Controller ControllerToProto(const controllers::ControllerSet& set,
                                 controllers::ControllerKind kind);
/// A preset: its resolved scenario and its tuning of every controller.
v1::Preset PresetToProto(const scenes::Scenario& preset);
/// Every controller, each parameter with its default taken from `defaults`.
v1::ListControllersResponse DescribeControllers(const controllers::ControllerSet& defaults);

/// The end of a run: reason, metrics (undefined ones absent), counts, times.
v1::RunSummary SummaryToProto(const sim::RunResult& result);
v1::EndReason EndReasonToProto(sim::EndReason reason);

/// A library field error rewritten onto the request's paths: the proto nests the segments of
/// an actuator ("faults.actuators[2][0].rho" → "faults.actuators[2].segments[0].rho").
std::string RequestFieldPath(absl::string_view message);

}  // namespace armbench::server
