#include "scenes/bullet_arm.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyLink.h>
#include <LinearMath/btAlignedObjectArray.h>

#include <cassert>
#include <cmath>
#include <limits>
#include <string>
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
  if (spec.links.empty()) return Check::Invalid(path.Field("links"), "must not be empty");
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
    if (!(link.joint_axis.norm() > 1e-12)) {
      return Check::Invalid(at.Field("joint_axis"),
                            absl::StrCat("must be a nonzero vector, got (", link.joint_axis.x(),
                                         ", ", link.joint_axis.y(), ", ", link.joint_axis.z(),
                                         ")"));
    }
  }
  if (auto s = CheckFiniteVector(path.Field("base_position"), spec.base_position); !s.ok()) {
    return s;
  }
  if (auto s = CheckFiniteVector(path.Field("base_orientation"), spec.base_orientation);
      !s.ok()) {
    return s;
  }
  if (!(spec.base_orientation.norm() > 1e-12)) {
    return Check::Invalid(path.Field("base_orientation"), "must be a nonzero quaternion");
  }
  if (auto s = CheckFiniteVector(path.Field("gravity"), spec.gravity); !s.ok()) return s;
  return absl::OkStatus();
}

struct BulletArm::Impl {
  explicit Impl(const ArmSpec& s) : spec(s), model(s) {}

  ArmSpec spec;
  ArmDynamics model;
  std::unique_ptr<btMultiBody> body;
  btVector3 gravity{0, 0, 0};
  int n{0};
  // Scratch of the articulated-body algorithm, sized once in Create (resize within capacity
  // does not allocate). The const oracles (MassMatrix, Acceleration) use their own set.
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  btAlignedObjectArray<btMatrix3x3> scratch_m;
  mutable btAlignedObjectArray<btScalar> oracle_r;
  mutable btAlignedObjectArray<btVector3> oracle_v;
  mutable btAlignedObjectArray<btMatrix3x3> oracle_m;
  Eigen::VectorXd q, dq, tau_d;

  void CacheState() {
    for (int i = 0; i < n; ++i) {
      q[i] = body->getJointPos(i);
      dq[i] = body->getJointVel(i);
    }
  }

  // One ABA pass at the current state, dt = 0: refreshes the q-dependent caches (h, D⁻¹, the
  // parent rotations) and leaves q̈ at oracle_r[n + 6 ..]; velocities are untouched (Bullet adds
  // q̈·dt only for dt > 0). Forces and torques are zero between steps and are cleared after.
  void OracleAba() const {
    body->computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, oracle_r, oracle_v, oracle_m,
                                                               false, false, false);
  }
};

absl::StatusOr<std::unique_ptr<BulletArm>> BulletArm::Create(const ArmSpec& spec,
                                                             const base::FieldPath& path) {
  if (auto s = Validate(spec, path); !s.ok()) return s;
  auto impl = std::make_unique<Impl>(spec);
  const int n = static_cast<int>(spec.links.size());
  impl->n = n;
  impl->gravity = ToBt(spec.gravity);

  // Fixed base at base_position: its mass and inertia never enter the dynamics.
  impl->body = std::make_unique<btMultiBody>(n, 0.0, btVector3(0, 0, 0), /*fixedBase=*/true,
                                             /*canSleep=*/false);
  btMultiBody& body = *impl->body;
  body.setBasePos(ToBt(spec.base_position));
  const Eigen::Vector4d& o = spec.base_orientation;  // (x, y, z, w), base → world
  btQuaternion base_to_world(o[0], o[1], o[2], o[3]);
  base_to_world.normalize();
  body.setWorldToBaseRot(base_to_world.inverse());

  // Bullet's link frames sit at the COM: the pivot is com_offset behind it along local +x, and
  // the next pivot (length − com_offset) ahead of it. At q = 0 a link is aligned with its parent.
  for (int i = 0; i < n; ++i) {
    const LinkSpec& link = spec.links[i];
    const btVector3 parent_com_to_pivot =
        i == 0 ? btVector3(0, 0, 0)
               : btVector3(spec.links[i - 1].length - spec.links[i - 1].com_offset, 0, 0);
    const btVector3 pivot_to_com(link.com_offset, 0, 0);
    body.setupRevolute(i, link.mass, ToBt(link.inertia_diag), i - 1, btQuaternion::getIdentity(),
                       ToBt(link.joint_axis.normalized()), parent_com_to_pivot, pivot_to_com,
                       /*disableParentCollision=*/true);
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

Eigen::MatrixXd BulletArm::MassMatrix() const {
  const Impl& im = *impl_;
  const int n = im.n;
  im.OracleAba();
  // Column j of M⁻¹: the joint-acceleration response to a unit torque at joint j with no
  // velocity or gravity terms (calcAccelerationDeltasMultiDof, on the caches just refreshed).
  std::vector<btScalar> force(6 + n, 0.0), response(6 + n, 0.0);
  Eigen::MatrixXd inverse(n, n);
  for (int j = 0; j < n; ++j) {
    std::fill(force.begin(), force.end(), 0.0);
    force[6 + j] = 1.0;
    im.body->calcAccelerationDeltasMultiDof(force.data(), response.data(), im.oracle_r,
                                            im.oracle_v);
    for (int i = 0; i < n; ++i) inverse(i, j) = response[6 + i];
  }
  return inverse.inverse();
}

Eigen::VectorXd BulletArm::Acceleration(const Eigen::Ref<const Eigen::VectorXd>& tau) const {
  const Impl& im = *impl_;
  assert(tau.size() == im.n);
  btMultiBody& body = *im.body;
  for (int i = 0; i < im.n; ++i) {
    body.addJointTorque(i, tau[i]);
    body.addLinkForce(i, im.gravity * body.getLinkMass(i));
  }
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
    const LinkSpec& link = im.spec.links[i];
    const btVector3& w = omega[i + 1];
    energy += 0.5 * link.mass * vel[i + 1].length2();
    energy += 0.5 * (link.inertia_diag.x() * w.x() * w.x() + link.inertia_diag.y() * w.y() * w.y() +
                     link.inertia_diag.z() * w.z() * w.z());
    const btVector3 com = body.localPosToWorld(i, btVector3(0, 0, 0));
    energy -= link.mass * im.gravity.dot(com);
  }
  return energy;
}

btMultiBody& BulletArm::multibody() { return *impl_->body; }

void BulletArm::SyncState() { impl_->CacheState(); }

}  // namespace armbench::scenes
