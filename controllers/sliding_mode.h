#pragma once
// Sliding-mode control with a boundary layer on the nominal rigid-body model.
//
// J.-J. E. Slotine and W. Li, *Applied Nonlinear Control*, Prentice Hall, 1991, ch. 7
// ("Sliding Control"): the sliding variable s = (d/dt + λ)^(n−1)·e of Section 7.1 with n = 2,
// the equivalent control of the nominal model, and the switching term smoothed inside a
// boundary layer of thickness Φ (Section 7.2, sign(s) replaced by sat(s/Φ)):
//
//   s = ė + λ·e,
//   u = M̂(q)(q̈_d − λ·ė) + Ĉ(q,q̇)q̇ + Ĝ(q) − K·sat(s/Φ),
//
// with M̂, Ĉ, Ĝ the nominal arm's model (the oracle computed torque also uses: it knows the arm,
// not the faults) and sat applied per joint. Outside the layer (|s_i| > Φ) the switching term is
// ∓K: it dominates the uncertainty K must bound (here the effectiveness loss (1 − ρ)·u and ε, τ_d)
// and drives s into the layer in finite time; inside it the law is the smooth high gain K/Φ,
// which trades the chattering of sign(s) for a tracking error within Φ/λ once s is in the layer.
//
// A law without adaptive states; it needs the nominal model (arm scenes only).

#include <Eigen/Core>
#include <memory>

#include "absl/status/statusor.h"
#include "base/field_path.h"
#include "controllers/arm_model.h"
#include "controllers/controller.h"

namespace armbench::controllers {

struct SlidingModeParams {
  double lambda{20.0};  ///< sliding-surface slope λ > 0 [1/s]
  double k{200.0};      ///< switching gain K > 0 [N·m]
  double phi{0.1};      ///< boundary-layer thickness Φ > 0 [rad/s]
};
/// Errors name the field under `path`.
absl::Status Validate(const SlidingModeParams& p, const base::FieldPath& path = {});

class SlidingMode final : public Controller {
 public:
  /// model: the nominal arm, outlives the controller; null is refused.
  static absl::StatusOr<std::unique_ptr<SlidingMode>> Create(const SlidingModeParams& p,
                                                             const ArmModel* model,
                                                             const base::FieldPath& path = {});
  int dof() const override;
  void reset() override;
  /// Declares s, the sliding variable ė + λ·e (per joint).
  /// The law's declaration, the same for every instance (the registry row reads it too).
  static std::span<const StateInfo> DeclaredStates();
  std::span<const StateInfo> states() const override;
  void compute(const ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
               std::span<double> states) override;

 private:
  SlidingMode(const SlidingModeParams& p, const ArmModel* model);
  SlidingModeParams p_;
  const ArmModel* model_;
  std::unique_ptr<ArmModel::Data> model_data_;  // the model's working memory in this run
  Eigen::VectorXd de_, ddq_eq_;  // scratch, dim m
};

}  // namespace armbench::controllers
