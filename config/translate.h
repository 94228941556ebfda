#pragma once
// proto (armbench.v1) ↔ library (scenarios::Scenario, sim::RunResult) translation.
//
// A request starts from a preset (or the library defaults) and overrides what it sets; field
// errors name the request's field path ("controller.proposed.k: must be > 0, got -1"). The
// library's fields have the proto's names, so the paths read the same on both sides. Scene,
// faults, reference and options are translated by plain code on the generated accessors (a
// renamed proto field fails to build); the controllers' parameters through their registry
// schema (config/controller_proto.h, checked one to one against the proto by a test).

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "base/field_path.h"
#include "config/controller_proto.h"
#include "scenarios/scenario.h"
#include "sim/simulation.h"

namespace armbench::config {

/// Samples per SampleChunk when the request does not say.
inline constexpr int kDefaultChunkSamples = 1000;

/// What a request resolves to: the scenario to run and the chunk size asked for.
struct ResolvedRun {
  scenarios::Scenario scenario;
  int chunk_samples{kDefaultChunkSamples};
};

using ProtoParams = google::protobuf::Map<std::string, double>;
using ProtoBindings = google::protobuf::Map<std::string, std::string>;

/// Bytes of a scenario parameter's name.
inline constexpr std::size_t kMaxParamNameBytes = 64;

/// Starts from `preset` (empty: the library defaults) and applies every field the overrides set;
/// then merges `params` and `bindings` onto the preset's (an empty binding removes one) and
/// gives every bound field its expression's value over the params (SimulateRequest.bindings),
/// after the other overrides.
absl::StatusOr<ResolvedRun> ResolveScenario(std::string_view preset, const v1::Scene& scene,
                                            const v1::FaultScenario& faults,
                                            const v1::Reference& reference,
                                            const v1::RunOptions& options,
                                            const ProtoParams& params = {},
                                            const ProtoBindings& bindings = {});

/// True when the Controller's oneof is set.
bool HasController(const v1::Controller& controller);

/// Selects the law of the oneof (unset: keeps the scenario's; another law starts from the
/// scenario's preset's tuning of it) and applies its parameter overrides. `path` is the
/// Controller message's ("controller", "runs[2].controller"); errors name "<path>.<law>.<field>".
absl::Status ApplyController(const v1::Controller& controller, const base::FieldPath& path,
                             scenarios::Scenario* scenario);

/// The scenario with every field set (the controller run and its parameters included).
v1::Scenario ScenarioToProto(const scenarios::Scenario& scenario, int chunk_samples);
/// A preset: its resolved scenario and its tuning of every controller.
v1::Preset PresetToProto(const scenarios::Scenario& preset);

/// The end of a run: reason, metrics (undefined ones absent), counts, times.
v1::RunSummary SummaryToProto(const sim::RunResult& result);
v1::EndReason EndReasonToProto(sim::EndReason reason);
/// The lower-case name of a stored or streamed end reason ("completed", "diverged",
/// "cancelled"), as sim::EndReasonName names the run's own.
std::string EndReasonName(v1::EndReason reason);

}  // namespace armbench::config
