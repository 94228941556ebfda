#pragma once
// Recursive Newton–Euler inverse dynamics of a serial chain in general 3-D joint frames
// (revolute and prismatic joints): the nominal model that oracle controllers and tests use.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "controllers/arm_model.h"
#include "scenes/chain.h"
#include "scenes/scenario.h"

namespace armbench::scenes {

/// τ = M(q)q̈ + C(q,q̇)q̇ + G(q) + D q̇ + F sgn(q̇) of the chain's rigid links (D, F: the joints'
/// <dynamics> damping and Coulomb friction, zero for link-by-link arms; no faults, no
/// disturbance).
class ArmDynamics final : public controllers::ArmModel {
 public:
  explicit ArmDynamics(const ArmSpec& spec);
  explicit ArmDynamics(Chain chain);
  int dof() const override;
  void InverseDynamics(const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& dq,
                       const Eigen::Ref<const Eigen::VectorXd>& ddq,
                       Eigen::Ref<Eigen::VectorXd> tau) const override;
  /// M(q) column by column from InverseDynamics (dim m×m). Allocates: not for the hot path.
  Eigen::MatrixXd MassMatrix(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  const Chain& chain() const { return chain_; }

 private:
  Chain chain_;
  // Scratch for the recursion (mutable: InverseDynamics is logically const and must not allocate).
  mutable std::vector<Eigen::Matrix3d> rotation_;
  mutable std::vector<Eigen::Vector3d> offset_, omega_, domega_, acc_, force_, torque_;
};

}  // namespace armbench::scenes
