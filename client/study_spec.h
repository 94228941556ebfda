#pragma once
// Study specs (`armbench study SPEC.yaml`): the proto's StudySpec in YAML, checked, and expanded
// into points × variants, each a SweepRun whose request is the base with the point's and the
// variant's `PATH=VALUE` overrides applied. The order of points and the random draws are
// documented with StudySpec in proto/armbench/v1/armbench.proto.
//
//   name: k-sweep
//   base: {preset: paper-arm3, options: {duration: 2}}
//   axes:
//     - {paths: [controller.*.k], logspace: {start: 10, stop: 1000, count: 5}}
//   monte_carlo:
//     samples: 20
//     seed: 1
//     distributions:
//       - {name: fault_time, paths: [faults.actuators.0.segments.0.t_end,
//                                    faults.actuators.0.segments.1.t_start], uniform: {low: 1, high: 4}}
//   variants:
//     - {label: proposed, controller: {proposed: {}}}
//     - {label: proposed_k50, controller: {proposed: {k: 50}}}

#include <array>
#include <cstdint>
#include <string_view>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

/// Most runs (points × variants) one study may have.
inline constexpr std::int64_t kMaxStudyRuns = 100'000;

/// The columns of a study's results.csv besides its coordinates and metrics (a coordinate may
/// not take one of these names).
inline constexpr std::array<std::string_view, 8> kResultColumns = {
    "point", "variant", "end_reason", "end_time", "fault_time", "steps", "wall_time_s", "detail"};

/// One point of a study: its coordinates and the overrides that put the request there. Paths
/// may still hold `controller.*.` (resolved per variant by StudyRuns).
struct StudyPoint {
  std::int64_t index{0};
  std::vector<v1::StudyCoordinate> coordinates;
  std::vector<std::string> sets;  ///< PATH=VALUE
};

/// The YAML file, with `sets` (PATH=VALUE on the study's own fields, as --set does on a request:
/// "base.options.duration=1", "monte_carlo.samples=5", "axes.0.values=[0.5]") applied in order,
/// parsed into a StudySpec and checked; errors name the file and the field.
absl::StatusOr<v1::StudySpec> LoadStudySpec(const std::string& path,
                                            const std::vector<std::string>& sets = {});

/// Errors name the field path ("axes.0.linspace.count: must be >= 1, got 0").
absl::Status CheckStudySpec(const v1::StudySpec& spec);

/// The coordinate names in output order: the axes', then the distributions'.
std::vector<std::string> CoordinateNames(const v1::StudySpec& spec);

/// The values of one axis, as --set text.
absl::StatusOr<std::vector<std::string>> AxisValues(const v1::StudyAxis& axis);

/// Every point, in index order (grid points × Monte Carlo samples).
absl::StatusOr<std::vector<StudyPoint>> ExpandPoints(const v1::StudySpec& spec);

/// The variants to run: the spec's, or one (the base's controller, labelled by its name, or
/// "default" when the base names none).
std::vector<v1::StudyVariant> StudyVariants(const v1::StudySpec& spec);

/// A number as the shortest text that reads back to the same double ("0.1", "3.2071573").
std::string FormatNumber(double value);

/// Builds a point's request: the base with `sets` applied, in order. The one place the override
/// semantics are applied on the client; it is replaced by SimulateRequest.set once the server
/// applies overrides.
using PointRequestFn = std::function<absl::StatusOr<v1::SimulateRequest>(
    const v1::SimulateRequest& base, const std::vector<std::string>& sets)>;

/// One SweepRun per point × variant (point-major), keyed by RunKey. The run's overrides are the
/// spec's `set`, then the variant's, then the point's.
absl::StatusOr<std::vector<v1::SweepRun>> StudyRuns(const v1::StudySpec& spec,
                                                    const std::vector<StudyPoint>& points,
                                                    const PointRequestFn& point_request);

/// The key of a run for resuming: FNV-1a (64 bit) over its variant label and the deterministic
/// serialization of its request, as 16 hex digits.
std::string RunKey(const std::string& variant, const v1::SimulateRequest& request);

}  // namespace armbench::client
