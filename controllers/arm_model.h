#pragma once

#include <Eigen/Core>

namespace armbench::controllers {

/// A rigid-body model an oracle controller may know: τ = M(q)q̈ + C(q,q̇)q̇ + G(q).
/// Implemented by scenes/ (no Bullet here). Must not allocate.
class ArmModel {
 public:
  virtual ~ArmModel() = default;
  virtual int dof() const = 0;
  /// q, dq, ddq, tau: dim m.
  virtual void InverseDynamics(const Eigen::Ref<const Eigen::VectorXd>& q,
                               const Eigen::Ref<const Eigen::VectorXd>& dq,
                               const Eigen::Ref<const Eigen::VectorXd>& ddq,
                               Eigen::Ref<Eigen::VectorXd> tau) const = 0;
};

}  // namespace armbench::controllers
