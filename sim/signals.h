#pragma once
// The signal table: what every run records, and how a run's list is resolved from it, the
// controller's own declaration (Controller::states()) and the plant's units. Trajectory, the
// server's chunks and RunHeader, the CLI's CSV and its figures all read the resolved list; no
// other list of signals exists.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "controllers/state_info.h"
#include "scenes/plant.h"

namespace armbench::sim {

using controllers::Dimension;
using controllers::Width;

/// Where a loop signal's values come from: the loop's buffer it reads (the simulation binds each
/// row to its buffer by this, never by the row's position).
enum class LoopValue {
  kTime,        ///< t of the step
  kQ,           ///< the plant's true q
  kDq,          ///< the plant's true q̇
  kQRef,        ///< q_d(t)
  kError,       ///< e = q − q_d (true state)
  kU,           ///< the law's command u
  kUa,          ///< the actuator chain's output u_a
  kRho,         ///< ρ(t) of the paper's stage
  kUMin,        ///< the envelopes over a decimation window (u and u_a themselves at decimation 1)
  kUMax,
  kUaMin,
  kUaMax,
  kLambdaMin,   ///< Assumption 4 at the last control tick
  kLambdaMax,
  kQMeasured,   ///< the sensor chain's q (what the law reads)
  kDqMeasured,  ///< the sensor chain's q̇
};

/// A row of the closed loop's own signal table.
struct SignalSpec {
  std::string_view name;
  Width width;
  Dimension unit;
  std::string_view doc;
  LoopValue source;
};

/// The signals of every run, in record order; the controller's declared signals follow them.
inline constexpr SignalSpec kLoopSignals[] = {
    {"t", Width::kScalar, {.time = 1}, "time at the start of the physics step", LoopValue::kTime},
    {"q", Width::kPerJoint, {.position = 1}, "joint positions q (x1)", LoopValue::kQ},
    {"dq", Width::kPerJoint, {.position = 1, .time = -1}, "joint velocities q̇ (x2)",
     LoopValue::kDq},
    {"q_ref", Width::kPerJoint, {.position = 1}, "desired positions q_d(t)", LoopValue::kQRef},
    {"e", Width::kPerJoint, {.position = 1}, "tracking error e = q − q_d", LoopValue::kError},
    {"u", Width::kPerJoint, {.input = 1},
     "control input u commanded by the law (held over the control period)", LoopValue::kU},
    {"u_a", Width::kPerJoint, {.input = 1},
     "actuator output u_a the plant receives: the actuator chain's (sat(b·ρ(t)·u + ε(t)) "
     "without stage faults)",
     LoopValue::kUa},
    {"rho", Width::kPerJoint, {}, "actuator effectiveness ρ_i(t) (the diagonal of ρ(t))",
     LoopValue::kRho},
    // The envelopes: what decimation would hide (a law chattering at the step rate shows its
    // true width). A sample at step k stands for the steps [k, k + decimation) before the next
    // sample (fewer at the end of a run).
    {"u_min", Width::kPerJoint, {.input = 1},
     "min of u_i over the sample's decimation window [t, t + decimation·dt)", LoopValue::kUMin},
    {"u_max", Width::kPerJoint, {.input = 1},
     "max of u_i over the sample's decimation window [t, t + decimation·dt)", LoopValue::kUMax},
    {"u_a_min", Width::kPerJoint, {.input = 1},
     "min of u_a,i over the sample's decimation window [t, t + decimation·dt)", LoopValue::kUaMin},
    {"u_a_max", Width::kPerJoint, {.input = 1},
     "max of u_a,i over the sample's decimation window [t, t + decimation·dt)", LoopValue::kUaMax},
};

/// Assumption 4 along the run: recorded only when options.controllability.alpha is not off (the
/// eigen-decomposition is paid only then), right after kLoopSignals. Values of the last control
/// tick (held like u); NaN before the first tick or where g is not available. No unit is
/// claimed: it is that of α·g (none for α = M(q) and for the MIMO plant), as for the metrics
/// controllability_lambda_min/max.
inline constexpr SignalSpec kControllabilitySignals[] = {
    {"controllability_lambda_min", Width::kScalar, {},
     "λ*_m(t): smallest eigenvalue of αGρ + ρGᵀα, G = b·g (Assumption 4), at the last control "
     "tick", LoopValue::kLambdaMin},
    {"controllability_lambda_max", Width::kScalar, {},
     "λ*_M(t): largest eigenvalue of αGρ + ρGᵀα, G = b·g (Assumption 4), at the last control "
     "tick", LoopValue::kLambdaMax},
};

/// The sensor chain's output, what the law reads: recorded only when the run has a sensor fault
/// (scenes/fault_kinds.h), right after kControllabilitySignals' place. Values of the last
/// control tick (held like u). q, dq, e, the metrics, the divergence watch and Assumption 4 are
/// of the true state.
inline constexpr SignalSpec kSensorSignals[] = {
    {"q_meas", Width::kPerJoint, {.position = 1},
     "measured joint positions the law reads (the sensor chain's q), at the last control tick",
     LoopValue::kQMeasured},
    {"dq_meas", Width::kPerJoint, {.position = 1, .time = -1},
     "measured joint velocities the law reads (the sensor chain's q̇), at the last control tick",
     LoopValue::kDqMeasured},
};

/// The row of the loop's tables (kLoopSignals, kControllabilitySignals, kSensorSignals) named
/// `name`; null when none is.
const SignalSpec* FindLoopSignal(std::string_view name);

/// Who declares a signal.
enum class SignalSource {
  kLoop,        ///< kLoopSignals: every run has it
  kController,  ///< the run's controller (Controller::states())
};

/// One signal of a run, resolved.
struct SignalInfo {
  std::string name;
  Width shape{Width::kScalar};
  int width{1};      ///< values per sample: 1, or m for per-joint signals
  std::string unit;  ///< for this plant ("rad/s"); empty when dimensionless
  std::string doc;
  SignalSource source{SignalSource::kLoop};
  bool operator==(const SignalInfo&) const = default;
};

/// The unit of `d` for a plant with `units`: factors with positive powers joined by "·", then
/// "/" and the negative ones ("rad/s", "N²·m²·s", "rad/s²"); "1/s" when only negative powers
/// remain, "" when dimensionless.
std::string FormatUnit(Dimension d, const scenes::PlantUnits& units);

/// The signals of a run with m joints: kLoopSignals, then kControllabilitySignals when the run
/// measures Assumption 4 (`controllability`), kSensorSignals when it has a sensor fault
/// (`measured`), then the controller's `states`.
std::vector<SignalInfo> RunSignals(int m, const scenes::PlantUnits& units,
                                   std::span<const controllers::StateInfo> states,
                                   bool controllability = false, bool measured = false);

/// Values per sample of `signals` (the sum of their widths).
int SampleWidth(std::span<const SignalInfo> signals);

}  // namespace armbench::sim
