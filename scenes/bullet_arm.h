#pragma once
// A serial arm (revolute and prismatic joints in general 3-D frames) as a Featherstone
// btMultiBody, in double precision.

#include <Eigen/Core>
#include <memory>

#include "absl/status/statusor.h"
#include "base/field_path.h"
#include "scenes/chain.h"
#include "scenes/plant.h"
#include "scenes/specs.h"

class btMultiBody;

namespace armbench::scenes {

/// Check of an arm spec, errors naming the field under `path` ("scene.arm.links[1].mass: must be
/// > 0, got 0"; the root path gives "links[1].mass: …"); a URDF arm's model is checked when it
/// is parsed (urdf_arm.h).
absl::Status Validate(const ArmSpec& spec, const base::FieldPath& path = {});

/// A rigid body's mass [kg], centre of mass [m] and inertia about it [kg·m²] in a link frame.
struct LinkInertia {
  double mass{0.0};
  Eigen::Vector3d com{Eigen::Vector3d::Zero()};
  Eigen::Matrix3d inertia{Eigen::Matrix3d::Zero()};
};

/// The last link and the payload it carries as one body: masses add, the COM is their
/// mass-weighted mean, the inertias add about it (parallel-axis theorem).
LinkInertia CombineWithPayload(const ChainLink& link, const PayloadSpec& payload);

/// The arm as Bullet steps it: damping 0, no sleeping, velocity clamp raised, no
/// self-collision, torques applied on every step, one fixed semi-implicit Euler step per call.
/// Stepped directly (ABA + position update), without a btMultiBodyDynamicsWorld: same trajectory,
/// fewer cycles (see bench/).
class BulletArm final : public Plant {
 public:
  /// Errors name the field under `path`.
  static absl::StatusOr<std::unique_ptr<BulletArm>> Create(const ArmSpec& spec,
                                                           const base::FieldPath& path = {});
  /// A general chain (a URDF's, or ChainFromLinks): revolute and prismatic joints, full inertia
  /// tensors (Bullet's body frames are their principal axes), <dynamics> losses as joint torques.
  /// The chain must be valid (urdf_arm.h checks a URDF's).
  static absl::StatusOr<std::unique_ptr<BulletArm>> Create(const Chain& chain);
  ~BulletArm() override;

  int dof() const override;
  void Reset(const Eigen::Ref<const Eigen::VectorXd>& q0,
             const Eigen::Ref<const Eigen::VectorXd>& dq0) override;
  void Step(double t, double dt, const Eigen::Ref<const Eigen::VectorXd>& u_a,
            Disturbance* disturbance) override;
  const Eigen::VectorXd& q() const override;
  const Eigen::VectorXd& dq() const override;
  const controllers::ArmModel* nominal_model() const override;
  /// Revolute joints: rad and N·m; prismatic ones: m and N. An arm with both has one unit per
  /// signal for joints of two kinds: "(rad|m)" and "(N·m|N)", each joint's the one of its kind.
  PlantUnits units() const override;

  /// M⁻¹(q) (dim m×m) from Bullet's articulated-body unit responses (no allocation); refreshes
  /// the multibody's q-dependent caches (the next Step() computes its own).
  bool InputGain(double t, Eigen::Ref<Eigen::MatrixXd> g) override;
  bool has_mass_matrix() const override { return true; }
  /// Rebuilds the last link of the multibody as CombineWithPayload(link, payload) (null: the
  /// link as built), keeping q and q̇; nominal_model() and chain() keep the arm as built.
  absl::Status SetPayload(const PayloadSpec* payload) override;

  /// Bullet's own joint-space mass matrix M(q) at the current q (dim m×m), from the
  /// articulated-body unit responses of the multibody (for tests and oracles). Refreshes the
  /// multibody's caches, as InputGain.
  Eigen::MatrixXd MassMatrix();

  /// The chain the arm was built from (joint names, limits, <dynamics>).
  const Chain& chain() const;

  /// Kinetic + potential energy [J] at the current state (for tests).
  double Energy() const;

  /// Bullet's forward dynamics q̈ = M⁻¹(τ − C q̇ − G) [rad/s²] (dim m) at the current state under
  /// joint torque tau (dim m), from the articulated-body algorithm; the state is not changed
  /// (for tests and oracles). Refreshes the multibody's caches, as InputGain.
  Eigen::VectorXd Acceleration(const Eigen::Ref<const Eigen::VectorXd>& tau);

  /// The underlying Featherstone body, for tests and benchmarks that step it through a
  /// btMultiBodyDynamicsWorld (callers need BT_USE_DOUBLE_PRECISION). q()/dq() only follow
  /// Step() and Reset(): after moving the body by other means, call SyncState().
  btMultiBody& multibody();
  /// Re-reads q, q̇ from the multibody into the q()/dq() cache.
  void SyncState();

 private:
  struct Impl;
  explicit BulletArm(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace armbench::scenes
