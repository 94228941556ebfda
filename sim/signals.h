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

/// A row of the closed loop's own signal table.
struct SignalSpec {
  std::string_view name;
  Width width;
  Dimension unit;
  std::string_view doc;
};

/// The signals of every run, in record order; the controller's declared signals follow them.
inline constexpr SignalSpec kLoopSignals[] = {
    {"t", Width::kScalar, {.time = 1}, "time at the start of the physics step"},
    {"q", Width::kPerJoint, {.position = 1}, "joint positions q (x1)"},
    {"dq", Width::kPerJoint, {.position = 1, .time = -1}, "joint velocities q̇ (x2)"},
    {"q_ref", Width::kPerJoint, {.position = 1}, "desired positions q_d(t)"},
    {"e", Width::kPerJoint, {.position = 1}, "tracking error e = q − q_d"},
    {"u", Width::kPerJoint, {.input = 1},
     "control input u commanded by the law (held over the control period)"},
    {"u_a", Width::kPerJoint, {.input = 1},
     "actuator output u_a = sat(b·ρ(t)·u + ε(t)) the plant receives"},
    {"rho", Width::kPerJoint, {}, "actuator effectiveness ρ_i(t) (the diagonal of ρ(t))"},
    // The envelopes: what decimation would hide (a law chattering at the step rate shows its
    // true width). A sample at step k stands for the steps [k, k + decimation) before the next
    // sample (fewer at the end of a run).
    {"u_min", Width::kPerJoint, {.input = 1},
     "min of u_i over the sample's decimation window [t, t + decimation·dt)"},
    {"u_max", Width::kPerJoint, {.input = 1},
     "max of u_i over the sample's decimation window [t, t + decimation·dt)"},
    {"u_a_min", Width::kPerJoint, {.input = 1},
     "min of u_a,i over the sample's decimation window [t, t + decimation·dt)"},
    {"u_a_max", Width::kPerJoint, {.input = 1},
     "max of u_a,i over the sample's decimation window [t, t + decimation·dt)"},
};

/// Assumption 4 along the run: recorded only when options.controllability.alpha is not off (the
/// eigen-decomposition is paid only then), right after kLoopSignals. Values of the last control
/// tick (held like u); NaN before the first tick or where g is not available. No unit is
/// claimed: it is that of α·g (none for α = M(q) and for the MIMO plant), as for the metrics
/// controllability_lambda_min/max.
inline constexpr SignalSpec kControllabilitySignals[] = {
    {"controllability_lambda_min", Width::kScalar, {},
     "λ*_m(t): smallest eigenvalue of αGρ + ρGᵀα, G = b·g (Assumption 4), at the last control "
     "tick"},
    {"controllability_lambda_max", Width::kScalar, {},
     "λ*_M(t): largest eigenvalue of αGρ + ρGᵀα, G = b·g (Assumption 4), at the last control "
     "tick"},
};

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
/// measures Assumption 4 (`controllability`), then the controller's `states`.
std::vector<SignalInfo> RunSignals(int m, const scenes::PlantUnits& units,
                                   std::span<const controllers::StateInfo> states,
                                   bool controllability = false);

/// Values per sample of `signals` (the sum of their widths).
int SampleWidth(std::span<const SignalInfo> signals);

}  // namespace armbench::sim
