#pragma once
// The controller interface: one call per control period, caller-owned buffers, no allocation.

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>

#include "controllers/state_info.h"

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

/// A control law u = κ(t, q, q̇, q_d, …) with internal (adaptive) state.
///
/// compute() is called once per control period h: it writes u for the state measured at t,
/// using the adaptive states *at t*, and the values at t of the signals the law declares in
/// states(); then it advances its states to t + h by one explicit Euler step of their laws (the
/// adaptive states integrate at the control rate).
/// Never allocates, never throws: the parameters were validated at construction.
///
/// The closed loop records, streams, writes and plots every declared signal, and derives the
/// metrics max_<name> and final_<name> of every adaptive one; nothing else names them.
class Controller {
 public:
  virtual ~Controller() = default;

  /// Joint count m this controller was built for.
  virtual int dof() const = 0;

  /// Restores the initial adaptive state (ζ(0), θ̂(0)).
  virtual void reset() = 0;

  /// The law's own signals, in the order compute() writes them (empty: none). A law with a
  /// filtered error declares it (s, per joint); a law without one (PD, computed torque, open
  /// loop) declares none, so its records have no s columns rather than columns of NaN.
  virtual std::span<const StateInfo> states() const { return {}; }

  /// u: dim m, control input [the plant's input unit]; states: StatesWidth(states(), m) values,
  /// the declared signals at t in states() order (per-joint ones as m consecutive values);
  /// h: control period [s] > 0.
  virtual void compute(const ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
                       std::span<double> states) = 0;

  /// False when compute() needs an answer from outside the loop that has not come yet (a law
  /// evaluated by a client): a run advanced piece by piece (sim::Simulation::Advance) stops
  /// before the tick's compute until it is. Built-in laws are always ready.
  virtual bool ready() const { return true; }
};

}  // namespace armbench::controllers
