#pragma once
// Recursive Newton–Euler inverse dynamics of a serial chain in general 3-D joint frames
// (revolute and prismatic joints): the nominal model that oracle controllers and tests use.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <memory>
#include <vector>

#include "controllers/arm_model.h"
#include "scenes/chain.h"
#include "scenes/specs.h"

namespace armbench::scenes {

/// ArmDynamics' working memory (controllers::ArmModel::Data): the recursion's per-link frames,
/// velocities, accelerations and forces, sized for a chain of `links` links.
struct ArmDynamicsData final : controllers::ArmModel::Data {
  explicit ArmDynamicsData(std::size_t links);
  std::vector<Eigen::Matrix3d> rotation;
  std::vector<Eigen::Vector3d> offset, omega, domega, acc, force, torque;
};

/// τ = M(q)q̈ + C(q,q̇)q̇ + G(q) + D q̇ + F sgn(q̇) of the chain's rigid links (D, F: the joints'
/// <dynamics> damping and Coulomb friction, zero for link-by-link arms; no faults, no
/// disturbance). The model is immutable; an evaluation writes only the ArmDynamicsData it is
/// given, so one model serves any number of runs and threads.
class ArmDynamics final : public controllers::ArmModel {
 public:
  explicit ArmDynamics(const ArmSpec& spec);
  explicit ArmDynamics(Chain chain);
  int dof() const override;
  /// An ArmDynamicsData for this chain.
  std::unique_ptr<Data> MakeData() const override;
  /// `data`: an ArmDynamicsData of this model's dof (MakeData()).
  void InverseDynamics(Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& dq,
                       const Eigen::Ref<const Eigen::VectorXd>& ddq,
                       Eigen::Ref<Eigen::VectorXd> tau) const override;
  /// M(q) column by column from InverseDynamics (dim m×m). Allocates: not for the hot path.
  Eigen::MatrixXd MassMatrix(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  const Chain& chain() const { return chain_; }

 private:
  Chain chain_;
};

}  // namespace armbench::scenes
