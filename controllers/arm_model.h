#pragma once

#include <Eigen/Core>
#include <memory>

namespace armbench::controllers {

/// A rigid-body model an oracle controller may know: τ = M(q)q̈ + C(q,q̇)q̇ + G(q).
/// Implemented by scenes/ (no Bullet here). As Pinocchio's Model and Data: the model is
/// immutable (const, shareable between runs and threads); what an evaluation writes lives in a
/// Data that the caller owns (one per run) and passes in. Must not allocate.
class ArmModel {
 public:
  /// The working memory of one model's InverseDynamics, made by that model's MakeData(). A
  /// model that needs none keeps this empty one.
  class Data {
   public:
    virtual ~Data() = default;
  };

  virtual ~ArmModel() = default;
  virtual int dof() const = 0;
  /// Working memory sized for this model (allocates: made before the loop, e.g. by a law's
  /// constructor).
  virtual std::unique_ptr<Data> MakeData() const { return std::make_unique<Data>(); }
  /// q, dq, ddq, tau: dim m. `data`: from this model's MakeData(); overwritten.
  virtual void InverseDynamics(Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                               const Eigen::Ref<const Eigen::VectorXd>& dq,
                               const Eigen::Ref<const Eigen::VectorXd>& ddq,
                               Eigen::Ref<Eigen::VectorXd> tau) const = 0;
};

}  // namespace armbench::controllers
