#pragma once
// The actuator fault model (af) and the disturbance τ_d, compiled from a FaultScenarioSpec.

#include <Eigen/Core>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "base/field_path.h"
#include "scenes/expression.h"
#include "scenes/plant.h"
#include "scenes/specs.h"

namespace armbench::scenes {

/// u_a = sat(b·ρ(t)·u + ε(t)), ρ diagonal and piecewise per actuator (segments [t_start, t_end)),
/// and the disturbance τ_d(t, q, q̇). The controller never sees any of it.
class FaultModel final : public Disturbance {
 public:
  /// m: actuator count; field errors name the spec path ("faults.actuators[2][0].rho: ...").
  /// Errors name the field under `path` ("faults.actuators[0].segments[1].rho: …").
  static absl::StatusOr<std::unique_ptr<FaultModel>> Create(
      const FaultScenarioSpec& spec, int m,
      const base::FieldPath& path = base::FieldPath().Field("faults"),
      const std::map<std::string, double>& constants = {});
  ~FaultModel() override;

  /// A signal of (af) that came out non-finite in Apply(): ρ_i, ε_i or u_a,i.
  struct NonFinite {
    enum class Signal { kRho, kEpsilon, kAppliedInput };
    Signal signal;
    int actuator;  ///< i, 0-based
    /// Its name in the run's signals and divergence reason: "rho2", "epsilon1", "ua3".
    std::string name() const;
  };

  /// Writes u_a and the diagonal of ρ (dim m) at (t, q, q̇) for the control u. A non-finite ρ_i,
  /// ε_i or u_a,i is no fault of the model but the run's divergence: the first one stops it and
  /// is returned; nullopt when every value is finite. Allocation-free.
  std::optional<NonFinite> Apply(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                                 const Eigen::Ref<const Eigen::VectorXd>& dq,
                                 const Eigen::Ref<const Eigen::VectorXd>& u,
                                 Eigen::Ref<Eigen::VectorXd> u_a, Eigen::Ref<Eigen::VectorXd> rho);

  /// Tells the model that Apply() is called at the times k·dt (as the loop computes them,
  /// static_cast<double>(k)·dt, k = 0, 1, …). Then ρ_i and ε_i of an actuator whose pieces all
  /// read no state are evaluated ahead, kBlockSteps steps at a time
  /// (ExpressionContext::EvaluateAtTimes), instead of once per Apply(): the same values, bit
  /// for bit. The expressions that read the state (τ_d = 0.02*dq1*sin(t), the other actuators'
  /// ρ_i, ε_i) get their parts of t alone evaluated ahead the same way, and the rest per step
  /// (ExpressionContext::EvaluateWithParts): bit for bit too. Apply() and Evaluate() at any
  /// other time evaluate per call, as without it. dt ≤ 0 turns it off.
  void SetStepTimes(double dt);
  static constexpr int kBlockSteps = ExpressionContext::kBlockValues;

  /// The diagonal of ρ (dim m) alone at (t, q, q̇): what Apply() would use, without u (the check
  /// before a run samples the profiles with it). Non-finite values are written as they are.
  void Rho(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
           const Eigen::Ref<const Eigen::VectorXd>& dq, Eigen::Ref<Eigen::VectorXd> rho);

  /// One piece [t_start, t_end) of an actuator's ρ profile; outside its pieces ρ_i = 1.
  struct RhoPiece {
    double t_start;
    double t_end;
    bool uses_time;  ///< ρ reads t; else it is one value for a given state (q, q̇)
    bool uses_state;  ///< ρ reads some q_i or q̇_i; else it is a function of t alone
    /// ρ's text: with t (and the state when it reads it) it determines ρ's value, muparser's
    /// functions being pure (the pre-run check memoises by it).
    std::string rho;
  };
  /// Actuator `i`'s pieces (0-based), in time order and disjoint.
  std::vector<RhoPiece> RhoPieces(int i) const;
  /// ρ of actuator `i`'s piece `piece` (an index into RhoPieces(i)) at (t, q, q̇).
  double PieceRho(int i, int piece, double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                  const Eigen::Ref<const Eigen::VectorXd>& dq);
  /// PieceRho at every time of `times` (state held at (q, q̇)) into `out`, bit for bit, in
  /// blocks (ExpressionContext::EvaluateAtTimes).
  void PieceRhoAtTimes(int i, int piece, std::span<const double> times,
                       const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& dq, std::span<double> out);

  /// τ_d (the plant calls this). Non-finite values pass through to the plant's state.
  void Evaluate(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& dq,
                Eigen::Ref<Eigen::VectorXd> out) override;

  /// True when the scenario has a disturbance (else plants may skip the call).
  bool has_disturbance() const;

  /// Index (0-based) of the first τ_d component that evaluated non-finite since the last
  /// Create/ClearDisturbanceError, or −1: the loop names it when the state blows up.
  int disturbance_error() const;
  void ClearDisturbanceError();

  /// The first instant > 0 at which any actuator's profile switches segment (the paper's jump
  /// at 3 s / 5 s); +Inf when the profile never switches.
  double first_fault_time() const;
  /// The torque limits |u_a,i| <= limit_i, dim m; empty when there is no saturation.
  const Eigen::VectorXd& saturation_limits() const;

 private:
  FaultModel(int m);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armbench::scenes
