#include "scenes/bullet_arm.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyLink.h>
#include <LinearMath/btAlignedObjectArray.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "base/check.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "scenes/arm_dynamics.h"

#ifndef BT_USE_DOUBLE_PRECISION
#error "bullet_arm.cc must be built with BT_USE_DOUBLE_PRECISION (bullet-float64)"
#endif
static_assert(sizeof(btScalar) == sizeof(double), "Bullet must be double precision");

namespace armbench::scenes {
namespace {

using base::Check;

// A Vector3 / Quaternion message's components by name ("gravity.y: must be finite, got nan").
absl::Status CheckFiniteVector(const base::FieldPath& field, const auto& v) {
  static constexpr const char* kNames[] = {"x", "y", "z", "w"};
  for (int k = 0; k < static_cast<int>(v.size()); ++k) {
    if (absl::Status s = Check::Finite(field.Field(kNames[k]), v[k]); !s.ok()) return s;
  }
  return absl::OkStatus();
}

btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }

}  // namespace

absl::Status Validate(const ArmSpec& spec, const base::FieldPath& path) {
  const bool urdf_arm = !spec.urdf.empty() || !spec.model.empty();  // checked by urdf_arm.cc
  if (spec.links.empty() && !urdf_arm) {
    return Check::Invalid(path.Field("links"), "must not be empty");
  }
  for (size_t i = 0; i < spec.links.size(); ++i) {
    const LinkSpec& link = spec.links[i];
    const base::FieldPath at = path.Field("links").Index(i);
    if (auto s = Check::Positive(at.Field("mass"), link.mass); !s.ok()) return s;
    if (auto s = Check::NonNegative(at.Field("length"), link.length); !s.ok()) return s;
    if (auto s = Check::Finite(at.Field("com_offset"), link.com_offset); !s.ok()) return s;
    static constexpr const char* kAxes[] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      if (auto s = Check::Positive(at.Field("inertia_diag").Field(kAxes[k]), link.inertia_diag[k]);
          !s.ok()) {
        return s;
      }
    }
    if (auto s = CheckFiniteVector(at.Field("joint_axis"), link.joint_axis); !s.ok()) return s;
    // The axis is normalised by its norm: a norm that overflows (components beyond ~1e154)
    // would turn it into NaN/zero and the run would fail later, blamed on the state.
    if (!std::isfinite(link.joint_axis.squaredNorm())) {
      return Check::Invalid(
          at.Field("joint_axis"),
          absl::StrCat("its norm must be finite (|components| < 1e154), got (",
                       base::Shortest(link.joint_axis.x()), ", ",
                       base::Shortest(link.joint_axis.y()), ", ",
                       base::Shortest(link.joint_axis.z()), ")"));
    }
    if (!(link.joint_axis.norm() > 1e-12)) {
      return Check::Invalid(at.Field("joint_axis"),
                            absl::StrCat("must be a nonzero vector, got (",
                                         base::Shortest(link.joint_axis.x()), ", ",
                                         base::Shortest(link.joint_axis.y()), ", ",
                                         base::Shortest(link.joint_axis.z()), ")"));
    }
  }
  if (auto s = CheckFiniteVector(path.Field("base_position"), spec.base_position); !s.ok()) {
    return s;
  }
  if (auto s = CheckFiniteVector(path.Field("base_orientation"), spec.base_orientation);
      !s.ok()) {
    return s;
  }
  if (!std::isfinite(spec.base_orientation.squaredNorm())) {
    return Check::Invalid(path.Field("base_orientation"),
                          "its norm must be finite (|components| < 1e154)");
  }
  if (!(spec.base_orientation.norm() > 1e-12)) {
    return Check::Invalid(path.Field("base_orientation"), "must be a nonzero quaternion");
  }
  if (auto s = CheckFiniteVector(path.Field("gravity"), spec.gravity); !s.ok()) return s;
  return absl::OkStatus();
}

struct BulletArm::Impl {
  explicit Impl(Chain c) : chain(std::move(c)), model(chain) {}

  Chain chain;
  ArmDynamics model;
  std::unique_ptr<btMultiBody> body;
  btVector3 gravity{0, 0, 0};
  int n{0};
  bool joint_losses{false};      // some joint has <dynamics> damping or friction
  std::vector<btVector3> principal_inertia;  // Bullet's diagonal inertia of each link frame
  // The last link's parent's principal axes and COM (link frame), for rebuilding the last link
  // when a payload changes it (SetPayload).
  Eigen::Matrix3d last_parent_axes{Eigen::Matrix3d::Identity()};
  Eigen::Vector3d last_parent_com{Eigen::Vector3d::Zero()};
  // Scratch of the articulated-body algorithm, sized once in Create (resize within capacity
  // does not allocate). The oracles (InputGain, MassMatrix, Acceleration) use their own set.
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  btAlignedObjectArray<btMatrix3x3> scratch_m;
  btAlignedObjectArray<btScalar> oracle_r;
  btAlignedObjectArray<btVector3> oracle_v;
  btAlignedObjectArray<btMatrix3x3> oracle_m;
  Eigen::VectorXd q, dq, tau_d;
  // Unit force and response of InputGain (6 base + n joint entries), sized once in Create.
  std::vector<btScalar> unit_force, unit_response;

  void CacheState() {
    for (int i = 0; i < n; ++i) {
      q[i] = body->getJointPos(i);
      dq[i] = body->getJointVel(i);
    }
  }

  // The joints' <dynamics> losses −d·q̇ − f·sgn(q̇) at the current q̇, added as joint torques
  // (explicit: evaluated at the step's start like the controls).
  void AddJointLosses() {
    for (int i = 0; i < n; ++i) {
      const ChainLink& link = chain.links[i];
      const double v = dq[i];
      const double sign = v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
      body->addJointTorque(i, -link.damping * v - link.friction * sign);
    }
  }

  // One ABA pass at the current state, dt = 0: refreshes the q-dependent caches (h, D⁻¹, the
  // parent rotations) and leaves q̈ at oracle_r[n + 6 ..]; velocities are untouched (Bullet adds
  // q̈·dt only for dt > 0). Forces and torques are zero between steps and are cleared after.
  void OracleAba() {
    body->computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, oracle_r, oracle_v, oracle_m,
                                                               false, false, false);
  }

  // M⁻¹(q) column by column: the joint-acceleration response to a unit torque at joint j with no
  // velocity or gravity terms (calcAccelerationDeltasMultiDof, on the caches OracleAba refreshed).
  template <class Out>
  void InverseMass(Out& inverse) {
    OracleAba();
    for (int j = 0; j < n; ++j) {
      std::fill(unit_force.begin(), unit_force.end(), 0.0);
      unit_force[static_cast<std::size_t>(6 + j)] = 1.0;
      body->calcAccelerationDeltasMultiDof(unit_force.data(), unit_response.data(), oracle_r,
                                           oracle_v);
      for (int i = 0; i < n; ++i) inverse(i, j) = unit_response[static_cast<std::size_t>(6 + i)];
    }
  }
};

namespace {

btMatrix3x3 ToBt(const Eigen::Matrix3d& m) {
  return btMatrix3x3(m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1),
                     m(2, 2));
}

btQuaternion ToBtQuaternion(const Eigen::Matrix3d& m) {
  btQuaternion out;
  ToBt(m).getRotation(out);
  return out;
}

// A link's principal frame: inertia = V·diag(λ)·Vᵀ with V a proper rotation (link-frame axes of
// Bullet's body frame). A diagonal tensor keeps V = I exactly.
struct PrincipalFrame {
  Eigen::Matrix3d axes{Eigen::Matrix3d::Identity()};
  Eigen::Vector3d moments{Eigen::Vector3d::Ones()};
};

PrincipalFrame Principal(const Eigen::Matrix3d& inertia) {
  PrincipalFrame out;
  if (inertia(0, 1) == 0.0 && inertia(0, 2) == 0.0 && inertia(1, 2) == 0.0 &&
      inertia(1, 0) == 0.0 && inertia(2, 0) == 0.0 && inertia(2, 1) == 0.0) {
    out.moments = inertia.diagonal();
    return out;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(inertia);
  out.axes = solver.eigenvectors();
  out.moments = solver.eigenvalues();
  if (out.axes.determinant() < 0.0) out.axes.col(2) = -out.axes.col(2);
  return out;
}

// Sets up link i of `body` with its joint from `link` and the given mass, COM and inertia (link
// frame; the link's own or the link with a payload); returns the principal axes (link frame) of
// Bullet's body frame, which sits at the COM:
//   rotParentToThis = (V_pᵀ R0_i V_i)ᵀ, axis = V_iᵀ a_i, parent COM → pivot = V_pᵀ (p_i − c_p),
//   pivot → COM = V_iᵀ c_i, with the base as parent 0 (V = I, c = 0). The joint then turns
//   the body frame by Rot(V_iᵀ a_i, q) = V_iᵀ Rot(a_i, q) V_i: the link frame's motion.
// With `rebuild` the link exists and is rewritten in place (its joint position kept):
// setupRevolute/setupPrismatic are for building, they also add the link's dof to the body's
// totals (m_dofCount), which a second call would count twice.
Eigen::Matrix3d SetupLink(btMultiBody& body, int i, const ChainLink& link, double mass,
                          const Eigen::Vector3d& com, const Eigen::Matrix3d& inertia,
                          const Eigen::Matrix3d& parent_axes, const Eigen::Vector3d& parent_com,
                          btVector3* principal_inertia, bool rebuild = false) {
  const PrincipalFrame frame = Principal(inertia);
  *principal_inertia = ToBt(frame.moments);
  const Eigen::Matrix3d parent_to_this =
      (parent_axes.transpose() * link.origin_rotation * frame.axes).transpose();
  const Eigen::Vector3d axis = frame.axes.transpose() * link.axis.normalized();
  const Eigen::Vector3d parent_com_to_pivot =
      parent_axes.transpose() * (link.origin_translation - parent_com);
  const Eigen::Vector3d pivot_to_com = frame.axes.transpose() * com;
  const btQuaternion rotation = ToBtQuaternion(parent_to_this);
  if (rebuild) {  // the constants setupRevolute/setupPrismatic write, and nothing else
    btMultibodyLink& l = body.getLink(i);
    l.m_mass = mass;
    l.m_inertiaLocal = ToBt(frame.moments);
    l.m_zeroRotParentToThis = rotation;
    l.m_dVector = ToBt(pivot_to_com);
    l.m_eVector = ToBt(parent_com_to_pivot);
    if (link.type == JointType::kRevolute) {
      l.setAxisTop(0, ToBt(axis));
      l.setAxisBottom(0, ToBt(axis).cross(ToBt(pivot_to_com)));
    } else {
      l.setAxisTop(0, 0.0, 0.0, 0.0);
      l.setAxisBottom(0, ToBt(axis));
      l.m_cachedRotParentToThis = rotation;  // a prismatic joint's cache never updates it
    }
    l.updateCacheMultiDof();
    return frame.axes;
  }
  if (link.type == JointType::kRevolute) {
    body.setupRevolute(i, mass, ToBt(frame.moments), i - 1, rotation, ToBt(axis),
                       ToBt(parent_com_to_pivot), ToBt(pivot_to_com),
                       /*disableParentCollision=*/true);
  } else {
    body.setupPrismatic(i, mass, ToBt(frame.moments), i - 1, rotation, ToBt(axis),
                        ToBt(parent_com_to_pivot), ToBt(pivot_to_com),
                        /*disableParentCollision=*/true);
  }
  return frame.axes;
}

}  // namespace

absl::StatusOr<std::unique_ptr<BulletArm>> BulletArm::Create(const ArmSpec& spec,
                                                             const base::FieldPath& path) {
  if (auto s = Validate(spec, path); !s.ok()) return s;
  return Create(ChainFromLinks(spec));
}

absl::StatusOr<std::unique_ptr<BulletArm>> BulletArm::Create(const Chain& chain) {
  if (chain.links.empty()) return absl::InvalidArgumentError("links: must not be empty");
  auto impl = std::make_unique<Impl>(chain);
  const int n = static_cast<int>(chain.links.size());
  impl->n = n;
  impl->gravity = ToBt(chain.gravity);

  // Fixed base at base_position: its mass and inertia never enter the dynamics.
  impl->body = std::make_unique<btMultiBody>(n, 0.0, btVector3(0, 0, 0), /*fixedBase=*/true,
                                             /*canSleep=*/false);
  btMultiBody& body = *impl->body;
  body.setBasePos(ToBt(chain.base_position));
  const Eigen::Quaterniond& o = chain.base_orientation;  // base → world
  btQuaternion base_to_world(o.x(), o.y(), o.z(), o.w());
  base_to_world.normalize();
  body.setWorldToBaseRot(base_to_world.inverse());

  // Bullet's link frames sit at the COM along the principal axes (V_i in link i's frame).
  Eigen::Matrix3d parent_axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d parent_com = Eigen::Vector3d::Zero();
  impl->principal_inertia.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const ChainLink& link = chain.links[i];
    impl->last_parent_axes = parent_axes;
    impl->last_parent_com = parent_com;
    parent_axes = SetupLink(body, i, link, link.mass, link.com, link.inertia, parent_axes,
                            parent_com, &impl->principal_inertia[static_cast<std::size_t>(i)]);
    impl->joint_losses = impl->joint_losses || link.damping != 0.0 || link.friction != 0.0;
    parent_com = link.com;
  }
  body.finalizeMultiDof();

  // A multibody that obeys its equations (Bullet's defaults: damping 0.04, sleeping on,
  // |q̇| ≤ 100 rad/s, self-collision on). The gyroscopic term ω × Iω belongs to the rigid-body
  // equations; without it a non-planar chain departs from Newton–Euler (tests).
  body.setLinearDamping(0.0);
  body.setAngularDamping(0.0);
  body.setCanSleep(false);
  body.setMaxCoordinateVelocity(std::numeric_limits<btScalar>::infinity());
  body.setHasSelfCollision(false);
  body.setUseGyroTerm(true);

  impl->q = Eigen::VectorXd::Zero(n);
  impl->dq = Eigen::VectorXd::Zero(n);
  impl->tau_d = Eigen::VectorXd::Zero(n);
  impl->unit_force.assign(static_cast<std::size_t>(6 + n), 0.0);
  impl->unit_response.assign(static_cast<std::size_t>(6 + n), 0.0);
  // Size every scratch buffer now so that Step() never allocates.
  body.computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, impl->scratch_r, impl->scratch_v,
                                                            impl->scratch_m, false, false, false);
  impl->OracleAba();
  body.clearForcesAndTorques();
  impl->CacheState();
  return std::unique_ptr<BulletArm>(new BulletArm(std::move(impl)));
}

BulletArm::BulletArm(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
BulletArm::~BulletArm() = default;

int BulletArm::dof() const { return impl_->n; }

void BulletArm::Reset(const Eigen::Ref<const Eigen::VectorXd>& q0,
                      const Eigen::Ref<const Eigen::VectorXd>& dq0) {
  assert(q0.size() == impl_->n && dq0.size() == impl_->n);
  btMultiBody& body = *impl_->body;
  body.clearForcesAndTorques();
  for (int i = 0; i < impl_->n; ++i) {
    body.setJointPos(i, q0[i]);  // Bullet's revolute q: +q about the axis, relative to the parent
    body.setJointVel(i, dq0[i]);
  }
  impl_->CacheState();
}

// One semi-implicit Euler step, in the order btMultiBodyDynamicsWorld::stepSimulation uses
// (solveExternalForces → integrateTransforms): gravity as link forces m_i·g and the joint
// torques, ABA → q̇ += q̈·dt, clear the forces, q += q̇·dt.
void BulletArm::Step(double t, double dt, const Eigen::Ref<const Eigen::VectorXd>& u_a,
                     Disturbance* disturbance) {
  Impl& im = *impl_;
  btMultiBody& body = *im.body;
  if (disturbance != nullptr) {
    disturbance->Evaluate(t, im.q, im.dq, im.tau_d);
    for (int i = 0; i < im.n; ++i) body.addJointTorque(i, u_a[i] - im.tau_d[i]);
  } else {
    for (int i = 0; i < im.n; ++i) body.addJointTorque(i, u_a[i]);
  }
  if (im.joint_losses) im.AddJointLosses();
  for (int i = 0; i < im.n; ++i) body.addLinkForce(i, im.gravity * body.getLinkMass(i));
  body.computeAccelerationsArticulatedBodyAlgorithmMultiDof(dt, im.scratch_r, im.scratch_v,
                                                            im.scratch_m, false, false, false);
  body.clearForcesAndTorques();
  body.stepPositionsMultiDof(dt);
  im.CacheState();
}

const Eigen::VectorXd& BulletArm::q() const { return impl_->q; }
const Eigen::VectorXd& BulletArm::dq() const { return impl_->dq; }
const controllers::ArmModel* BulletArm::nominal_model() const { return &impl_->model; }

Eigen::MatrixXd BulletArm::MassMatrix() {
  Eigen::MatrixXd inverse(impl_->n, impl_->n);
  impl_->InverseMass(inverse);
  return inverse.inverse();
}

bool BulletArm::InputGain(double /*t*/, Eigen::Ref<Eigen::MatrixXd> g) {
  assert(g.rows() == impl_->n && g.cols() == impl_->n);
  impl_->InverseMass(g);
  return true;
}

Eigen::VectorXd BulletArm::Acceleration(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  Impl& im = *impl_;
  assert(tau.size() == im.n);
  btMultiBody& body = *im.body;
  for (int i = 0; i < im.n; ++i) {
    body.addJointTorque(i, tau[i]);
    body.addLinkForce(i, im.gravity * body.getLinkMass(i));
  }
  if (im.joint_losses) im.AddJointLosses();
  im.OracleAba();
  body.clearForcesAndTorques();
  Eigen::VectorXd ddq(im.n);
  for (int i = 0; i < im.n; ++i) ddq[i] = im.oracle_r[body.getNumDofs() + 6 + i];
  return ddq;
}

double BulletArm::Energy() const {
  const Impl& im = *impl_;
  const btMultiBody& body = *im.body;
  // Link-frame (COM-frame) velocities of every body, index 0 the base.
  std::vector<btVector3> omega(im.n + 1), vel(im.n + 1);
  body.compTreeLinkVelocities(omega.data(), vel.data());
  double energy = 0.0;
  for (int i = 0; i < im.n; ++i) {
    const double mass = body.getLinkMass(i);  // with a payload, if one is attached
    const btVector3& inertia = im.principal_inertia[i];  // the body frame is principal
    const btVector3& w = omega[i + 1];
    energy += 0.5 * mass * vel[i + 1].length2();
    energy += 0.5 * (inertia.x() * w.x() * w.x() + inertia.y() * w.y() * w.y() +
                     inertia.z() * w.z() * w.z());
    const btVector3 com = body.localPosToWorld(i, btVector3(0, 0, 0));
    energy -= mass * im.gravity.dot(com);
  }
  return energy;
}

const Chain& BulletArm::chain() const { return impl_->chain; }

LinkInertia CombineWithPayload(const ChainLink& link, const PayloadSpec& payload) {
  // I about c of a body of mass m with COM at p: I_p + m·((dᵀd)·1 − d·dᵀ), d = p − c.
  const auto shifted = [](double mass, const Eigen::Vector3d& d) -> Eigen::Matrix3d {
    return mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  };
  LinkInertia out;
  out.mass = link.mass + payload.mass;
  out.com = (link.mass * link.com + payload.mass * payload.com) / out.mass;
  out.inertia = link.inertia + shifted(link.mass, link.com - out.com) + payload.inertia +
                shifted(payload.mass, payload.com - out.com);
  out.inertia = 0.5 * (out.inertia + out.inertia.transpose());  // exactly symmetric
  return out;
}

absl::Status BulletArm::SetPayload(const PayloadSpec* payload) {
  Impl& im = *impl_;
  const int last = im.n - 1;
  const ChainLink& link = im.chain.links[static_cast<std::size_t>(last)];
  const LinkInertia body_inertia = payload == nullptr
                                       ? LinkInertia{link.mass, link.com, link.inertia}
                                       : CombineWithPayload(link, *payload);
  SetupLink(*im.body, last, link, body_inertia.mass, body_inertia.com, body_inertia.inertia,
            im.last_parent_axes, im.last_parent_com,
            &im.principal_inertia[static_cast<std::size_t>(last)], /*rebuild=*/true);
  im.CacheState();
  return absl::OkStatus();
}

PlantUnits BulletArm::units() const {
  bool revolute = false, prismatic = false;
  for (const ChainLink& link : impl_->chain.links) {
    (link.type == JointType::kPrismatic ? prismatic : revolute) = true;
  }
  if (prismatic && !revolute) return {"m", "N"};
  if (prismatic) return {"(rad|m)", "(N·m|N)"};
  return {"rad", "N·m"};
}

btMultiBody& BulletArm::multibody() { return *impl_->body; }

void BulletArm::SyncState() { impl_->CacheState(); }

}  // namespace armbench::scenes
