#pragma once
// The controller interface: one call per control period, caller-owned buffers, no allocation.

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string_view>

namespace armbench::controllers {

/// What a controller measures at one control instant. All vectors have dimension m (joints).
struct ControlInput {
  double t{0.0};                         ///< time [s]
  Eigen::Ref<const Eigen::VectorXd> q;   ///< joint positions q (x1) [rad]
  Eigen::Ref<const Eigen::VectorXd> dq;  ///< joint velocities q̇ (x2) [rad/s]
  Eigen::Ref<const Eigen::VectorXd> q_ref;    ///< desired q_d(t) [rad]
  Eigen::Ref<const Eigen::VectorXd> dq_ref;   ///< q̇_d(t) [rad/s]
  Eigen::Ref<const Eigen::VectorXd> ddq_ref;  ///< q̈_d(t) [rad/s²]
};

/// What a controller reports besides u, for the log. NaN where the law has no such signal.
struct ControlTrace {
  double zeta{std::numeric_limits<double>::quiet_NaN()};       ///< Nussbaum argument ζ
  double theta_hat{std::numeric_limits<double>::quiet_NaN()};  ///< adaptive estimate θ̂
  double hbar{std::numeric_limits<double>::quiet_NaN()};       ///< Nussbaum gain ħ(ζ)
};

/// A control law u = κ(t, q, q̇, q_d, …) with internal (adaptive) state.
///
/// compute() is called once per control period h: it writes u and the filtered error s for the
/// state measured at t, using the adaptive states *at t*, then advances those states to t + h by
/// one explicit Euler step of their laws (the adaptive states integrate at the control rate).
/// The trace returned describes the states used for this u (their values at t).
/// Never allocates, never throws: the parameters were validated at construction.
class Controller {
 public:
  virtual ~Controller() = default;

  /// Joint count m this controller was built for.
  virtual int dof() const = 0;

  /// Restores the initial adaptive state (ζ(0), θ̂(0)).
  virtual void reset() = 0;

  /// u: dim m, control input [N·m]; s: dim m, filtered error s = λ1·e + ė (NaN for laws without
  /// one); h: control period [s] > 0.
  virtual ControlTrace compute(const ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
                               Eigen::Ref<Eigen::VectorXd> s) = 0;
};

}  // namespace armbench::controllers
