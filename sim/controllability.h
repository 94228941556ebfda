#pragma once
// Assumption 4 measured along a run: the extreme eigenvalues λ*_m(t), λ*_M(t) of
//   αGρ + ρGᵀα,   G = b·g(x̄, t),                                           (Assumption 4)
// at every control tick, for a chosen auxiliary matrix α (scenarios::ControllabilitySpec), and the
// pre-run check of the fault profiles against the PLOE model 0 < ρ_i ≤ 1 (Section IV-A).

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Cholesky>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "scenarios/scenario.h"
#include "scenes/expression.h"
#include "scenes/fault_model.h"
#include "scenes/plant.h"

namespace armbench::sim {

/// "off", "identity", "rho", "inertia", "matrix".
std::string_view AlphaName(scenarios::AlphaKind kind);
absl::StatusOr<scenarios::AlphaKind> ParseAlphaKind(std::string_view name);

/// What the run saw of Assumption 4. The margin is signed in the run's direction: the direction
/// is the sign of the trace at the first tick (+1: positive definite expected, −1: negative
/// definite), and margin(t) = λ*_m(t) for +1, −λ*_M(t) for −1. The condition holds at a tick iff
/// margin > 0 (the matrix is definite, with the sign it started with: "uniformly" definite).
struct ControllabilityResult {
  bool measured{false};
  int direction{0};                  ///< +1 / −1 as above; 0 when not measured
  std::optional<double> min_margin;  ///< smallest margin over the run
  std::optional<double> min_margin_time;  ///< where [s]
  std::optional<double> fail_fraction;    ///< fraction of the control ticks with margin ≤ 0
  std::optional<double> first_violation_time;  ///< first tick with margin ≤ 0 [s]; none: holds
  std::optional<double> last_violation_time;   ///< last such tick [s]
  std::optional<double> lambda_min_min, lambda_max_max;  ///< ranges of λ*_m, λ*_M
  /// kMatrix only: smallest eigenvalue of α itself over the run and the first tick where α is
  /// not positive definite (Assumption 4 needs α > 0).
  std::optional<double> alpha_min_eigenvalue;
  std::optional<double> alpha_first_not_positive_time;
  // Its metrics (controllability_min_margin, …) are rows of the metric table (sim/metrics.h);
  // Simulation::Run() copies them into RunResult::metrics.
};

/// The measurement for one run. Not thread-safe; Reset() before each run; Update() never
/// allocates.
class ControllabilityMonitor {
 public:
  /// m: dimension; polarity: b; has_mass_matrix: the plant's g is M⁻¹ (α = M possible).
  /// Errors name "options.controllability.…".
  static absl::StatusOr<std::unique_ptr<ControllabilityMonitor>> Create(
      const scenarios::ControllabilitySpec& spec, int m, double polarity, bool has_mass_matrix,
      const std::map<std::string, double>& constants = {});

  void Reset();
  /// At a control tick t: reads g from the plant, ρ (diagonal, dim m) from the fault model.
  /// False when g is not available or not finite (then λ* are NaN for this tick).
  bool Update(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
              scenes::Plant& plant, const Eigen::VectorXd& rho);
  double lambda_min() const { return lambda_min_; }  ///< λ*_m at the last tick (NaN before)
  double lambda_max() const { return lambda_max_; }  ///< λ*_M at the last tick
  double margin() const { return margin_; }          ///< margin at the last tick (NaN before)
  const Eigen::MatrixXd& gain() const { return g_; }  ///< g at the last tick (without b)
  ControllabilityResult Finish() const;

 private:
  ControllabilityMonitor(const scenarios::ControllabilitySpec& spec, int m, double polarity);

  scenarios::AlphaKind kind_;
  int m_;
  double polarity_;
  std::unique_ptr<scenes::ExpressionContext> context_;  // kMatrix only
  std::vector<int> entries_;                            // m·m expression ids, row-major
  // Buffers, m×m, allocated once.
  Eigen::MatrixXd g_, alpha_, b_, a_, mass_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver_, alpha_solver_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  // Running state.
  double lambda_min_, lambda_max_, margin_;
  int direction_{0};
  long long ticks_{0}, failing_{0};
  double min_margin_, min_margin_time_{0}, first_violation_{-1}, last_violation_{-1};
  double lambda_min_min_, lambda_max_max_, alpha_min_eig_, alpha_first_bad_{-1};
};

/// One out-of-model value of a fault profile, found before the run.
struct RhoViolation {
  int actuator{0};      ///< 0-based
  double first_time{0};  ///< first control tick where it holds [s]
  double last_time{0};   ///< last such tick [s]
  double worst{0};       ///< the extreme value seen (min for ρ ≤ 0, max for ρ > 1)
  bool non_positive{false};  ///< true: ρ ≤ 0 (the actuator's sign flips or it is lost); false: ρ > 1
};

/// Checks every actuator's ρ_i(t) at the control ticks t_k = k·h, k < ticks (state held at
/// q0, q̇0: a profile that depends on the state is checked there only) and lists where it leaves
/// the PLOE range 0 < ρ ≤ 1. A fault piece whose ρ does not read t is evaluated once; only the
/// pieces that read t are sampled, at every one of their ticks, in blocks of ticks whose
/// summaries a process-wide memo keeps (by profile text, h and the held state): a study's later
/// points with the same profiles evaluate only the partial blocks at their pieces' ends.
/// Thread-safe for distinct FaultModels. Its cost grows with the ticks (a 10^9-step run's check
/// takes tens of seconds uncached), so `cancelled` is polled every 8192 ticks sampled: true
/// ends the check with CANCELLED (what the memo holds stays whole).
absl::StatusOr<std::vector<RhoViolation>> CheckRhoProfiles(
    scenes::FaultModel& faults, int m, double control_period, std::int64_t ticks,
    const Eigen::VectorXd& q0, const Eigen::VectorXd& dq0,
    const std::function<bool()>& cancelled = {});

/// Empties CheckRhoProfiles' memo (benchmarks of the uncached cost; tests).
void ClearRhoCheckMemo();

/// "rho2 <= 0 on [2, 20) s (min -0.5): outside the paper's PLOE model 0 < rho <= 1; the actuator
/// pushes the wrong way, Assumption 4 fails there"
std::string RhoWarning(const RhoViolation& v);

}  // namespace armbench::sim
