#pragma once
// The fault kinds of the actuator and sensor stages, declared once: name (= the field of the
// proto's ActuatorFault / SensorFault `kind` oneof), where it acts, its parameters with bounds,
// units and docs, the signals it shows in, and which of the paper's assumptions it keeps or
// breaks. The stages (scenes/actuator_chain.h, scenes/sensor_chain.h), the proto translation
// (config/translate.cc), `armbench list faults` and docs/faults.md all read this table; a new
// kind is one row here, its stage, and one proto message (docs/adding-a-fault.md).

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "base/check.h"
#include "base/field_path.h"
#include "scenes/specs.h"

namespace armbench::scenes {

/// Where a kind acts in the loop.
enum class FaultPlace {
  kActuator,  ///< on u_a,i of one actuator (the actuator chain)
  kSensor,    ///< on the measured q_i or q̇_i the law reads (the sensor chain)
};

/// The bound of a fault parameter beyond base::Bound.
enum class FaultBound {
  kFinite,       ///< any finite value
  kPositive,     ///< > 0
  kNonNegative,  ///< >= 0
  kProbability,  ///< in [0, 1]
  kSign,         ///< +1 or −1
  kSeed,         ///< an integer in [0, 2^53]
};
std::string_view FaultBoundText(FaultBound bound);  // "> 0", "in [0, 1]", "+1 or -1", …

struct FaultParam {
  std::string_view name;  ///< = the field of the kind's proto message
  FaultBound bound;
  bool optional;          ///< may be unset (NaN in StageFault::params); `doc` says what unset means
  std::string_view unit;  ///< "" dimensionless; "(q)" the sensed signal's unit (rad or rad/s)
  std::string_view doc;
};

/// What a run's check of a stage fault knows besides the fault.
struct FaultCheckContext {
  int m;                      ///< actuators / joints
  double dt;                  ///< physics step [s]
  double duration;            ///< run length [s]
  const FaultScenarioSpec* faults;  ///< the run's (saturation limits, …)
};

struct FaultKindRow {
  std::string_view name;
  FaultPlace place;
  std::string_view doc;  ///< one line, with the law of the stage
  std::span<const FaultParam> params;
  std::string_view records;      ///< the signals it shows in
  std::string_view assumptions;  ///< which of the paper's assumptions it keeps or breaks
  /// Set when a run with it leaves the paper's assumptions: its RunHeader warns (not refused).
  bool leaves_paper;
  /// The kind's own checks beyond each parameter's bound (a lock value within the saturation
  /// limit, …); null: none. Errors name `path` (the fault) and its fields.
  absl::Status (*check)(const StageFault& fault, const FaultCheckContext& context,
                        const base::FieldPath& path);
};

/// Every kind, actuator kinds first, each in the order its chain applies it.
std::span<const FaultKindRow> FaultKinds();

/// The row named `name` at `place`; null when there is none.
const FaultKindRow* FindFaultKind(std::string_view name, FaultPlace place);

/// The most physics steps a delay may span (τ/dt): its ring buffer is allocated before the run.
inline constexpr double kMaxDelaySteps = 1 << 20;

/// Checks one stage fault of a run (kind known at `place`, joint, window, parameter count,
/// bounds, the kind's own check). Errors name `path` and the field.
absl::Status CheckStageFault(const StageFault& fault, FaultPlace place,
                             const FaultCheckContext& context, const base::FieldPath& path);

/// The RunHeader warnings of the stage faults that leave the paper's assumptions, one line each
/// naming the field.
std::vector<std::string> StageFaultWarnings(const FaultScenarioSpec& faults,
                                            const base::FieldPath& path);

/// docs/faults.md: the stages' order and the table, generated from FaultKinds()
/// (tests/scenes/fault_kinds_test.cc fails when the file differs).
std::string FaultKindsMarkdown();

/// The first instant > 0 at which a stage fault starts or ends; +Inf when none does.
double FirstStageFaultTime(const FaultScenarioSpec& faults);

}  // namespace armbench::scenes
