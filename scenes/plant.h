#pragma once
// The plant interface: an m-input, m-output second-order system stepped at a fixed dt.

#include <Eigen/Core>
#include <string_view>

#include "absl/status/status.h"

#include "controllers/arm_model.h"
#include "scenes/specs.h"

namespace armbench::scenes {

/// A generalised disturbance d(t, q, q̇) (dim m) that a plant evaluates where its integrator
/// needs it: the arm subtracts it from the joint torque (M q̈ + C q̇ + G + τ_d = u_a); the MIMO
/// example adds it to ẋ2 (ẋ2 = f + g·u_a + d).
class Disturbance {
 public:
  virtual ~Disturbance() = default;
  virtual void Evaluate(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& dq,
                        Eigen::Ref<Eigen::VectorXd> out) = 0;
};

/// The units of a plant's quantities, from which every recorded signal's and metric's unit is
/// resolved (sim::FormatUnit). Factors are joined by "·" ("N·m"); empty: dimensionless.
struct PlantUnits {
  std::string_view position;  ///< of q and q_d ("rad" for a revolute arm)
  std::string_view input;     ///< of u and u_a ("N·m" for joint torques)
};

/// A plant: state (q, q̇) advanced by one fixed step per call with the actuator output u_a held
/// over the step. Step() never allocates; a non-finite state is left for the caller to detect.
class Plant {
 public:
  virtual ~Plant() = default;
  virtual int dof() const = 0;
  /// Sets the state; q0, dq0: dim m.
  virtual void Reset(const Eigen::Ref<const Eigen::VectorXd>& q0,
                     const Eigen::Ref<const Eigen::VectorXd>& dq0) = 0;
  /// Advances from t to t + dt [s] under actuator output u_a (dim m) [units().input];
  /// disturbance may be null (none).
  virtual void Step(double t, double dt, const Eigen::Ref<const Eigen::VectorXd>& u_a,
                    Disturbance* disturbance) = 0;
  virtual const Eigen::VectorXd& q() const = 0;
  virtual const Eigen::VectorXd& dq() const = 0;
  /// The units of q and of u.
  virtual PlantUnits units() const = 0;
  /// The input gain g of ẋ2 = f + g·u_a + d at the current state and time t (dim m×m): M⁻¹(q)
  /// for an arm, the g(x̄, t) of (afs1) for the MIMO example. For measuring the controllability
  /// condition of Assumption 4 (sim/controllability.h). Never allocates. False: the plant cannot
  /// say (then `g` is untouched). Not const: a plant may compute g with its own dynamics caches
  /// (the Bullet arm runs its articulated-body pass), which leaves the state as it was.
  virtual bool InputGain(double t, Eigen::Ref<Eigen::MatrixXd> g) {
    (void)t;
    (void)g;
    return false;
  }
  /// True when InputGain() is M⁻¹(q) of a mass matrix M (an arm), so α = M(q) is defined.
  virtual bool has_mass_matrix() const { return false; }
  /// Plant event (scenes/specs.h PayloadSpec): from now on the last link carries `payload`
  /// (null: none, the plant as built); the state is kept. Called between steps, never inside the
  /// loop's hot path; `payload` must have passed ValidatePayload (plant_factory.h). A plant
  /// without links refuses with INVALID_ARGUMENT.
  virtual absl::Status SetPayload(const PayloadSpec* payload) {
    (void)payload;
    return absl::InvalidArgumentError("this plant has no links to carry a payload");
  }
  /// The nominal rigid-body model, for oracle controllers (computed torque); null if the plant
  /// is not an arm. It keeps the arm as built (a payload is a change the model does not know).
  virtual const controllers::ArmModel* nominal_model() const { return nullptr; }
};

}  // namespace armbench::scenes
