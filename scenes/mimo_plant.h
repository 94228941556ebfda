#pragma once
// The numerical example (afs1) of Section IV as an analytic plant, integrated by RK4.

#include <Eigen/Core>
#include <memory>

#include "scenes/plant.h"

namespace armbench::scenes {

/// ẋ1 = x2,  ẋ2 = f(x̄) + g(x̄,t)·u_a + d(x̄,t),  m = 2, with
///   f = [0.5·x21·sin(x11); 0.6·x22·tanh(x21)],
///   g = [2+0.1cos(t), 2+0.1cos(x11·x21); 2+0.1sin(x12·x22), 3+0.1sin(t)].
/// d comes from the scenario's disturbance (evaluated at every RK4 stage); u_a is held over the
/// step. The polarity b of (afs1) is the scenario's fault polarity.
class PaperMimo2Plant final : public Plant {
 public:
  PaperMimo2Plant();
  int dof() const override { return 2; }
  void Reset(const Eigen::Ref<const Eigen::VectorXd>& q0,
             const Eigen::Ref<const Eigen::VectorXd>& dq0) override;
  void Step(double t, double dt, const Eigen::Ref<const Eigen::VectorXd>& u_a,
            Disturbance* disturbance) override;
  const Eigen::VectorXd& q() const override { return x1_; }
  const Eigen::VectorXd& dq() const override { return x2_; }
  /// The example is stated without units: x1, x2 and u are pure numbers.
  PlantUnits units() const override { return {"", ""}; }

  /// g(x̄, t) of (afs1) at the current state (the polarity b is the fault model's, not here).
  bool InputGain(double t, Eigen::Ref<Eigen::MatrixXd> g) override;

  /// ẋ2 at (t, x1, x2) for the given u_a and disturbance (exposed for tests).
  void Acceleration(double t, const Eigen::Vector2d& x1, const Eigen::Vector2d& x2,
                    const Eigen::Vector2d& u_a, Disturbance* disturbance,
                    Eigen::Vector2d& out) const;

 private:
  // State (dim 2 each), allocated once; Step() writes into them. The disturbance is called with
  // the fixed-size RK4 stage vectors directly (an Eigen::Ref binds them without a copy).
  Eigen::VectorXd x1_, x2_;
};

}  // namespace armbench::scenes
