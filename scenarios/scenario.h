#pragma once
// A scenario: plant, faults, reference and law, with the options of the run. It sits above both
// the controllers and the scenes it composes. Field names are the proto's (armbench.v1), so a
// path reads the same on both sides.

#include <map>
#include <string>
#include <vector>

#include "controllers/registry.h"
#include "scenes/specs.h"

namespace armbench::scenarios {

/// The auxiliary matrix α of Assumption 4: the run measures the extreme eigenvalues λ*_m, λ*_M of
/// αGρ + ρGᵀα (G = b·g, g the plant's input gain: M⁻¹(q) for an arm, (afs1)'s g for the MIMO
/// example) at every control tick (sim/controllability.h). kOff: not measured, no cost.
enum class AlphaKind {
  kOff,       ///< not measured
  kIdentity,  ///< α = I: the traditional condition gρ + ρgᵀ (Remark 13 i)
  kRho,       ///< α = ρ (Remark 13 ii)
  kInertia,   ///< α = M(q) (Remark 13 iii; arm scenes only)
  kMatrix,    ///< α given by `alpha_entries`
};

struct ControllabilitySpec {
  AlphaKind alpha{AlphaKind::kOff};
  /// kMatrix: the m·m entries of α, row-major, as expressions in t, q1..qm, dq1..dqm; entry
  /// (i, j) must be the same text as (j, i) (α is symmetric), positive definiteness is checked
  /// along the run.
  std::vector<std::string> alpha_entries;
};

struct RunOptions {
  double dt{1e-4};              ///< physics step [s] > 0
  double control_period{0.0};   ///< [s]; 0 = dt; must be a multiple of dt
  double duration{20.0};        ///< [s] > 0
  int decimation{1};            ///< record every n-th physics step, n ≥ 1
  double max_joint_velocity{1e3};  ///< |q̇_i| above this ends the run as diverged [q's unit/s]
  double settle_band{0.01};     ///< ‖e‖ band of settling_time / recovery_time [rad]
  ControllabilitySpec controllability{};  ///< Assumption 4 along the run (off by default)
  /// A diverged run is run again at dt/2 (same control period when it is a multiple of dt/2)
  /// and the reason says whether that one diverged too.
  bool confirm_divergence{false};
};

/// One simulation: the scene, its faults and reference (scenes/specs.h) composed with the law that
/// controls it and the run options. Presets are values of this type (scenarios/presets.h); the
/// server maps its proto onto it; sim/ runs it.
struct Scenario {
  std::string name;         ///< preset name, or empty
  std::string description;  ///< one line
  scenes::SceneSpec scene{};
  scenes::FaultScenarioSpec faults{};
  scenes::ReferenceSpec reference{};
  /// The law run and its parameters (the registry's default law with the library defaults
  /// unless set; a preset sets its own tuning, see scenarios/presets.h).
  controllers::ControllerConfig controller{controllers::DefaultController()};
  RunOptions options{};
  /// Named numbers ("t_fault" → 5) that the bindings' expressions use, and every expression of
  /// the run (ρ, ε, τ_d, the reference, α) as constants. Names: identifiers other than t, q<i>,
  /// dq<i>.
  std::map<std::string, double> params;
  /// Field path (the --set syntax, from the scenario's root: "faults.actuators.0.segments.1.
  /// t_start") → expression over the params ("t_fault"), whose value the field takes when the
  /// request is resolved (config/translate.h).
  std::map<std::string, std::string> bindings;
};

}  // namespace armbench::scenarios
