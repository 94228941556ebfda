#include "scenes/bullet_arm.h"

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <LinearMath/btAlignedAllocator.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <new>
#include <numbers>
#include <random>

#include "scenes/arm_dynamics.h"
#include "tests/scenes/planar_arm3_model.h"

// Allocation counters for the no-allocation tests: every operator new of the process and every
// Bullet allocation (btAlignedAllocSetCustom routes Bullet's malloc through here).
namespace {
std::atomic<long> g_heap_allocations{0};
void* CountingBulletAlloc(size_t size) {
  ++g_heap_allocations;
  return std::malloc(size);
}
void CountingBulletFree(void* p) { std::free(p); }
}  // namespace

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"  // malloc/free pair, as written
void* operator new(std::size_t size) {
  ++g_heap_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace armbench::scenes {
namespace bullet_arm_test {

using testing::PlanarArm3;
using testing::TableIArm;

// The paper-arm3 preset's arm (tests/scenarios/presets_test.cc checks that it is this one).
ArmSpec PaperArm3() { return TableIArm(); }

Eigen::Vector3d PaperQ0() { return Eigen::Vector3d(0.5, 0.1, 0.12); }

std::unique_ptr<BulletArm> MakeArm(const ArmSpec& spec) {
  auto arm = BulletArm::Create(spec);
  EXPECT_TRUE(arm.ok()) << arm.status();
  return std::move(arm).value();
}

// A smooth torque profile [N·m] that moves every joint well away from the free fall.
Eigen::Vector3d SmoothTorque(double t) {
  return Eigen::Vector3d(4.0 + 2.0 * std::sin(3.0 * t), 1.5 * std::cos(2.0 * t),
                         0.5 * std::sin(t) + 0.3);
}

// Largest |E(t) − E(0)| over `duration` of zero-torque motion from (q0, 0).
double EnergyDrift(const ArmSpec& spec, double dt, double duration) {
  auto arm = MakeArm(spec);
  arm->Reset(PaperQ0(), Eigen::Vector3d::Zero());
  const double e0 = arm->Energy();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3);
  const long steps = std::lround(duration / dt);
  double drift = 0.0;
  for (long s = 0; s < steps; ++s) {
    arm->Step(static_cast<double>(s) * dt, dt, zero, nullptr);
    drift = std::max(drift, std::abs(arm->Energy() - e0));
  }
  return drift;
}

// Bullet's semi-implicit (symplectic) Euler step is first order: the energy error of a smooth
// conservative motion is O(dt) (bounded, oscillating, no secular growth).
TEST(BulletArmTest, EnergyDriftWithoutTorqueIsSmallAndFirstOrder) {
  const ArmSpec spec = PaperArm3();
  const double drift = EnergyDrift(spec, 1e-4, 2.0);
  const double drift_half = EnergyDrift(spec, 5e-5, 2.0);
  // Measured (Release, x86-64): max |ΔE| = 3.72e-3 J at dt = 1e-4, 1.86e-3 J at dt/2, 9.3e-4 J
  // at dt/4 (ratio 2.000), against E(0) = 11.65 J (the arm's potential spans ±22 J). Bound: 2×
  // the measurement; the ratio of a first-order method is 2 (±5%).
  EXPECT_LT(drift, 7.5e-3);
  EXPECT_GT(drift, 0.0);
  const double ratio = drift / drift_half;
  EXPECT_GT(ratio, 1.9) << drift << " vs " << drift_half;
  EXPECT_LT(ratio, 2.1) << drift << " vs " << drift_half;
}

// Max-norm of the Bullet state error against an RK4 reference of the Lagrangian model.
double TrajectoryError(const ArmSpec& spec, double dt, double duration,
                       const Eigen::Vector3d& q_ref, const Eigen::Vector3d& dq_ref) {
  auto arm = MakeArm(spec);
  arm->Reset(PaperQ0(), Eigen::Vector3d::Zero());
  const long steps = std::lround(duration / dt);
  for (long s = 0; s < steps; ++s) {
    const double t = static_cast<double>(s) * dt;
    arm->Step(t, dt, SmoothTorque(t), nullptr);
  }
  return std::max((arm->q() - q_ref).cwiseAbs().maxCoeff(),
                  (arm->dq() - dq_ref).cwiseAbs().maxCoeff());
}

// The Bullet arm against the independent Lagrangian model, integrated by RK4 at h = 1e-5 (its
// global error O(h⁴) ≈ 1e-16 scale: exact at the tolerances below). Bullet's step is first
// order (and holds the torque over the step, also O(dt)), so its global error is C·dt.
TEST(BulletArmTest, TrajectoryMatchesLagrangianModelToFirstOrder) {
  const ArmSpec spec = PaperArm3();
  const PlanarArm3 lagrange = PlanarArm3::FromSpec(spec);
  const double duration = 1.5;
  Eigen::Vector3d q_ref = PaperQ0(), dq_ref = Eigen::Vector3d::Zero();
  lagrange.Rk4(q_ref, dq_ref, duration, 1e-5, SmoothTorque);
  const double err = TrajectoryError(spec, 1e-4, duration, q_ref, dq_ref);
  const double err_half = TrajectoryError(spec, 5e-5, duration, q_ref, dq_ref);
  // Measured (Release, x86-64): max |Δq|, |Δq̇| at t = 1.5 s = 3.64e-4 at dt = 1e-4, 1.82e-4 at
  // dt/2, 9.1e-5 at dt/4 (ratio 2.000), while q1 travels 2 rad; RK4 at h and 2h differ by
  // 6e-14. Bound: 2× the measurement; the ratio of a first-order method is 2 (±5%).
  EXPECT_LT(err, 7.5e-4);
  EXPECT_GT(err / err_half, 1.9) << err << " vs " << err_half;
  EXPECT_LT(err / err_half, 2.1) << err << " vs " << err_half;
}

// Exact identities (M(q), q̈, energy) between exact evaluations: rounding only, ~1e-14 on
// entries O(10); 1e-9 is far below any modelling or sign error.
constexpr double kExact = 1e-9;

TEST(BulletArmTest, MassMatrixEnergyAndAccelerationMatchLagrangianAndNewtonEuler) {
  const ArmSpec spec = PaperArm3();
  const PlanarArm3 lagrange = PlanarArm3::FromSpec(spec);
  auto arm = MakeArm(spec);
  const ArmDynamics rnea(spec);
  const auto rnea_data = rnea.MakeData();
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  std::uniform_real_distribution<double> rate(-4.0, 4.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d q(angle(rng), angle(rng), angle(rng));
    const Eigen::Vector3d dq(rate(rng), rate(rng), rate(rng));
    const Eigen::Vector3d tau(rate(rng), rate(rng), rate(rng));
    arm->Reset(q, dq);
    EXPECT_LT((arm->MassMatrix() - lagrange.Mass(q)).cwiseAbs().maxCoeff(), kExact);
    // The input gain g = M⁻¹ of ẋ2 = f + g·u_a (what Assumption 4 is measured with).
    Eigen::MatrixXd g(3, 3);
    ASSERT_TRUE(arm->InputGain(0.0, g));
    EXPECT_LT((g - lagrange.Mass(q).inverse()).cwiseAbs().maxCoeff(), kExact);
    EXPECT_NEAR(arm->Energy(), lagrange.Energy(q, dq), kExact);
    const Eigen::VectorXd ddq = arm->Acceleration(tau);
    EXPECT_LT((ddq - lagrange.Acceleration(q, dq, tau)).cwiseAbs().maxCoeff(), kExact);
    // Forward dynamics (ABA) inverted by inverse dynamics (RNEA) gives the torque back.
    Eigen::VectorXd tau_back(3);
    rnea.InverseDynamics(*rnea_data, q, dq, ddq, tau_back);
    EXPECT_LT((tau_back - tau).cwiseAbs().maxCoeff(), kExact);
    // The oracles leave the state alone.
    EXPECT_EQ(arm->q(), q);
    EXPECT_EQ(arm->dq(), dq);
  }
  // The nominal model is the same rigid chain.
  ASSERT_NE(arm->nominal_model(), nullptr);
  EXPECT_EQ(arm->nominal_model()->dof(), 3);
}

// A non-planar chain (axes z, y, x; unequal principal inertias; shifted, rotated base): Bullet
// and Newton–Euler agree only with Bullet's gyroscopic term ω × Iω on.
TEST(BulletArmTest, NonPlanarChainMatchesNewtonEuler) {
  ArmSpec spec;
  const Eigen::Vector3d axes[3] = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(),
                                   Eigen::Vector3d(1.0, 0.0, 1.0)};
  for (int i = 0; i < 3; ++i) {
    spec.links.push_back(LinkSpec{.mass = 1.0 + 0.3 * i,
                                  .length = 0.8 - 0.1 * i,
                                  .com_offset = 0.3 + 0.05 * i,
                                  .inertia_diag = Eigen::Vector3d(0.02, 0.15 + 0.1 * i, 0.2),
                                  .joint_axis = axes[i]});
  }
  spec.base_position = Eigen::Vector3d(0.1, -0.2, 0.3);
  spec.base_orientation = Eigen::Vector4d(0.2, -0.1, 0.3, 0.9).normalized();
  spec.gravity = Eigen::Vector3d(0.5, -9.81, 1.0);
  auto arm = MakeArm(spec);
  const ArmDynamics rnea(spec);
  const auto rnea_data = rnea.MakeData();
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  std::uniform_real_distribution<double> rate(-6.0, 6.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d q(angle(rng), angle(rng), angle(rng));
    const Eigen::Vector3d dq(rate(rng), rate(rng), rate(rng));
    const Eigen::Vector3d tau(rate(rng), rate(rng), rate(rng));
    arm->Reset(q, dq);
    EXPECT_LT((arm->MassMatrix() - rnea.MassMatrix(q)).cwiseAbs().maxCoeff(), kExact);
    const Eigen::VectorXd ddq = arm->Acceleration(tau);
    Eigen::VectorXd tau_back(3);
    rnea.InverseDynamics(*rnea_data, q, dq, ddq, tau_back);
    EXPECT_LT((tau_back - tau).cwiseAbs().maxCoeff(), kExact) << "trial " << trial;
  }
}

// Stepping the multibody directly is what btMultiBodyDynamicsWorld::stepSimulation(dt, 0) does
// for a lone multibody: the same operations in the same order, so the same bits.
TEST(BulletArmTest, DirectSteppingIsBitIdenticalToWorldStepping) {
  const ArmSpec spec = PaperArm3();
  auto direct = MakeArm(spec);
  auto in_world = MakeArm(spec);
  direct->Reset(PaperQ0(), Eigen::Vector3d::Zero());
  in_world->Reset(PaperQ0(), Eigen::Vector3d::Zero());

  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(spec.gravity.x(), spec.gravity.y(), spec.gravity.z()));
  btMultiBody& body = in_world->multibody();
  world.addMultiBody(&body);

  const double dt = 1e-4;
  for (int s = 0; s < 20000; ++s) {
    const double t = s * dt;
    const Eigen::Vector3d u = SmoothTorque(t);
    direct->Step(t, dt, u, nullptr);
    for (int i = 0; i < 3; ++i) body.addJointTorque(i, u[i]);
    world.stepSimulation(dt, 0);
  }
  in_world->SyncState();
  world.removeMultiBody(&body);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(direct->q()[i], in_world->q()[i]) << "joint " << i;
    EXPECT_EQ(direct->dq()[i], in_world->dq()[i]) << "joint " << i;
  }
  EXPECT_GT((direct->q() - PaperQ0()).norm(), 0.1);  // it did move
}

ArmSpec FreeWheel() {
  ArmSpec spec;
  spec.links.push_back(LinkSpec{.mass = 1.0,
                                .length = 1.0,
                                .com_offset = 0.5,
                                .inertia_diag = Eigen::Vector3d(0.1, 0.1, 0.1),
                                .joint_axis = Eigen::Vector3d::UnitZ()});
  spec.gravity = Eigen::Vector3d::Zero();
  return spec;
}

// Without gravity or torque a joint spins at constant rate: no damping (with Bullet's default
// 0.04 this wheel slows from 5 to 1.6 rad/s in the 10 s below). Only rounding can change q̇.
TEST(BulletArmTest, FreeJointKeepsItsVelocity) {
  auto arm = MakeArm(FreeWheel());
  Eigen::VectorXd q0(1), dq0(1), zero = Eigen::VectorXd::Zero(1);
  q0 << 0.0;
  dq0 << 5.0;
  arm->Reset(q0, dq0);
  const double dt = 1e-3;
  for (int s = 0; s < 10000; ++s) arm->Step(s * dt, dt, zero, nullptr);
  EXPECT_NEAR(arm->dq()[0], 5.0, 1e-12);
  // q advances by exactly q̇·dt per step: 50 rad after 10 s, accumulated rounding only.
  EXPECT_NEAR(arm->q()[0], 50.0, 1e-9);
}

// Bullet clamps |q̇| at 100 rad/s by default; the arm raises the clamp.
TEST(BulletArmTest, VelocityAbove100RadPerSecondIsNotClamped) {
  auto arm = MakeArm(FreeWheel());
  Eigen::VectorXd q0(1), dq0(1), u(1);
  q0 << 0.0;
  dq0 << 99.0;
  u << 0.35;  // I_joint = I + m c² = 0.35 kg·m²: q̈ = 1 rad/s²
  arm->Reset(q0, dq0);
  const double dt = 1e-2;
  for (int s = 0; s < 300; ++s) arm->Step(s * dt, dt, u, nullptr);
  // 99 + 300·0.01·1 = 102 rad/s (first-order exact for constant q̈: rounding only).
  EXPECT_NEAR(arm->dq()[0], 102.0, 1e-9);
  dq0 << 500.0;
  arm->Reset(q0, dq0);
  arm->Step(0.0, dt, Eigen::VectorXd::Zero(1), nullptr);
  EXPECT_EQ(arm->dq()[0], 500.0);
}

class ConstantDisturbance final : public Disturbance {
 public:
  void Evaluate(double, const Eigen::Ref<const Eigen::VectorXd>&,
                const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::VectorXd> out) override {
    out << 0.3, -0.2, 0.1;
  }
};

// M q̈ + C q̇ + G + τ_d = u_a: u_a = τ_d under the disturbance is the same motion as no torque.
TEST(BulletArmTest, DisturbanceIsSubtractedFromTheTorque) {
  const ArmSpec spec = PaperArm3();
  auto with = MakeArm(spec);
  auto without = MakeArm(spec);
  with->Reset(PaperQ0(), Eigen::Vector3d::Zero());
  without->Reset(PaperQ0(), Eigen::Vector3d::Zero());
  ConstantDisturbance d;
  const Eigen::Vector3d u(0.3, -0.2, 0.1);
  for (int s = 0; s < 1000; ++s) {
    with->Step(s * 1e-4, 1e-4, u, &d);
    without->Step(s * 1e-4, 1e-4, Eigen::Vector3d::Zero(), nullptr);
  }
  EXPECT_EQ(with->q(), without->q());
  EXPECT_EQ(with->dq(), without->dq());
}

TEST(BulletArmTest, StepInverseDynamicsAndInputGainDoNotAllocate) {
  auto arm = MakeArm(PaperArm3());
  arm->Reset(PaperQ0(), Eigen::Vector3d::Zero());
  ConstantDisturbance d;
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(3, 0.5);
  Eigen::VectorXd tau(3);
  const Eigen::VectorXd ddq = Eigen::VectorXd::Ones(3);
  const controllers::ArmModel& model = *arm->nominal_model();
  const auto model_data = model.MakeData();  // a run's: made before its loop
  btAlignedAllocSetCustom(CountingBulletAlloc, CountingBulletFree);
  const long before = g_heap_allocations.load();
  Eigen::MatrixXd g(3, 3);
  for (int s = 0; s < 100; ++s) {
    arm->Step(s * 1e-4, 1e-4, u, s % 2 == 0 ? &d : nullptr);
    model.InverseDynamics(*model_data, arm->q(), arm->dq(), ddq, tau);
    (void)arm->InputGain(s * 1e-4, g);
  }
  const long after = g_heap_allocations.load();
  btAlignedAllocSetCustom(std::malloc, std::free);
  EXPECT_EQ(after - before, 0);
  // The counter does count: the oracles allocate.
  btAlignedAllocSetCustom(CountingBulletAlloc, CountingBulletFree);
  (void)arm->Energy();
  btAlignedAllocSetCustom(std::malloc, std::free);
  EXPECT_GT(g_heap_allocations.load(), after);
}

TEST(BulletArmTest, QIsTheRelativeCounterClockwiseJointAngle) {
  // Link 0 straight up (q1 = π/2), link 1 back to horizontal (q2 = −π/2), link 2 folded back
  // (q3 = π): the potential energy names where every COM is.
  const ArmSpec spec = PaperArm3();
  auto arm = MakeArm(spec);
  arm->Reset(Eigen::Vector3d(std::numbers::pi / 2, -std::numbers::pi / 2, std::numbers::pi),
             Eigen::Vector3d::Zero());
  // COM heights: 0.5, 1.0, 1.0 (link 2 points along −x from (1, 1)).
  EXPECT_NEAR(arm->Energy(), 0.5 * 9.81 * (0.5 + 1.0 + 1.0), kExact);
}

struct BadSpecCase {
  const char* name;
  std::function<void(ArmSpec&)> edit;
  const char* message;
};

TEST(BulletArmTest, ValidateNamesTheBadField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const BadSpecCase cases[] = {
      {"no links", [](ArmSpec& s) { s.links.clear(); }, "links: must not be empty"},
      {"zero mass", [](ArmSpec& s) { s.links[1].mass = 0.0; }, "links[1].mass: must be > 0, got 0"},
      {"negative mass", [](ArmSpec& s) { s.links[0].mass = -2.0; },
       "links[0].mass: must be > 0, got -2"},
      {"nan mass", [nan](ArmSpec& s) { s.links[2].mass = nan; },
       "links[2].mass: must be finite, got nan"},
      {"zero inertia", [](ArmSpec& s) { s.links[0].inertia_diag[2] = 0.0; },
       "links[0].inertia_diag.z: must be > 0, got 0"},
      {"negative inertia", [](ArmSpec& s) { s.links[2].inertia_diag[0] = -1.0; },
       "links[2].inertia_diag.x: must be > 0, got -1"},
      {"negative length", [](ArmSpec& s) { s.links[1].length = -1.0; },
       "links[1].length: must be >= 0, got -1"},
      {"nan com", [nan](ArmSpec& s) { s.links[1].com_offset = nan; },
       "links[1].com_offset: must be finite, got nan"},
      {"zero axis", [](ArmSpec& s) { s.links[2].joint_axis.setZero(); },
       "links[2].joint_axis: must be a nonzero vector"},
      {"nan axis", [nan](ArmSpec& s) { s.links[0].joint_axis[1] = nan; },
       "links[0].joint_axis.y: must be finite, got nan"},
      {"nan gravity", [nan](ArmSpec& s) { s.gravity[1] = nan; }, "gravity.y: must be finite"},
      {"zero quaternion", [](ArmSpec& s) { s.base_orientation.setZero(); },
       "base_orientation: must be a nonzero quaternion"},
      // Finite components whose norm overflows: normalising made the axis NaN/zero and the run
      // failed later, blamed on the state.
      {"overflowing axis", [](ArmSpec& s) { s.links[1].joint_axis = {1e200, 0.0, 0.0}; },
       "links[1].joint_axis: its norm must be finite"},
      {"overflowing quaternion", [](ArmSpec& s) { s.base_orientation[3] = 1e300; },
       "base_orientation: its norm must be finite"},
  };
  EXPECT_TRUE(Validate(TableIArm()).ok());
  for (const BadSpecCase& c : cases) {
    ArmSpec spec = TableIArm();
    c.edit(spec);
    const absl::Status status = Validate(spec);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << c.name;
    EXPECT_NE(std::string(status.message()).find(c.message), std::string::npos)
        << c.name << ": " << status.message();
    EXPECT_FALSE(BulletArm::Create(spec).ok()) << c.name;
  }
}

// A payload event: the arm's last link rebuilt mid-run with a payload has Bullet's M(q) and q̈ of
// the arm built with the combined link from the start, here written out by hand for the planar
// arm (tip payload on +x: the parallel-axis shift of Iyy and Izz only), at several q.
TEST(BulletArmTest, PayloadEventGivesTheDynamicsOfTheArmBuiltWithThePayload) {
  const double mp = 1.2, lc = 0.5, m = 0.5, tip = 1.0;  // Table I's last link: m 0.5, l_c 0.5
  PayloadSpec payload{.t = 0.3, .mass = mp, .com = Eigen::Vector3d(tip, 0.0, 0.0),
                      .inertia = Eigen::Vector3d(0.01, 0.02, 0.03).asDiagonal()};
  ArmSpec loaded = PaperArm3();
  LinkSpec& last = loaded.links[2];
  const double c = (m * lc + mp * tip) / (m + mp);
  const double shift = m * (lc - c) * (lc - c) + mp * (tip - c) * (tip - c);
  last.mass = m + mp;
  last.com_offset = c;
  last.inertia_diag += Eigen::Vector3d(0.01, 0.02 + shift, 0.03 + shift);
  auto from_start = MakeArm(loaded);
  auto arm = MakeArm(PaperArm3());
  auto unloaded = MakeArm(PaperArm3());
  // Mid-run: a few steps, then the event; the state is kept.
  arm->Reset(PaperQ0(), Eigen::Vector3d(0.3, -0.2, 0.1));
  for (int k = 0; k < 10; ++k) arm->Step(k * 1e-3, 1e-3, Eigen::Vector3d(1.0, 0.5, 0.2), nullptr);
  const Eigen::VectorXd q_before = arm->q(), dq_before = arm->dq();
  ASSERT_TRUE(arm->SetPayload(&payload).ok());
  EXPECT_EQ(arm->q(), q_before);
  EXPECT_EQ(arm->dq(), dq_before);
  EXPECT_EQ(arm->multibody().getNumDofs(), 3);  // rebuilt in place, not set up again
  ASSERT_TRUE(arm->SetPayload(&payload).ok());  // twice: still 3
  EXPECT_EQ(arm->multibody().getNumDofs(), 3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  const Eigen::Vector3d tau(2.0, -1.0, 0.5);
  for (int trial = 0; trial < 8; ++trial) {
    const Eigen::Vector3d q(angle(rng), angle(rng), angle(rng));
    const Eigen::Vector3d dq(angle(rng), angle(rng), angle(rng));
    arm->Reset(q, dq);
    from_start->Reset(q, dq);
    unloaded->Reset(q, dq);
    EXPECT_LT((arm->MassMatrix() - from_start->MassMatrix()).cwiseAbs().maxCoeff(), 1e-12)
        << "trial " << trial;
    EXPECT_LT((arm->Acceleration(tau) - from_start->Acceleration(tau)).cwiseAbs().maxCoeff(),
              1e-12 * (1.0 + from_start->Acceleration(tau).cwiseAbs().maxCoeff()));
    // The payload changes the dynamics (the check above is not vacuous).
    EXPECT_GT((arm->MassMatrix() - unloaded->MassMatrix()).cwiseAbs().maxCoeff(), 0.1);
  }
  // Removing it gives the arm as built back; the nominal model never had it.
  ASSERT_TRUE(arm->SetPayload(nullptr).ok());
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::Vector3d q(angle(rng), angle(rng), angle(rng));
    arm->Reset(q, Eigen::Vector3d::Zero());
    unloaded->Reset(q, Eigen::Vector3d::Zero());
    EXPECT_LT((arm->MassMatrix() - unloaded->MassMatrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// The same in 3-D with a payload off the link's axes and with products of inertia (so Bullet's
// body frame of the combined link is rotated to its principal axes), the last joint revolute and
// prismatic: against Newton–Euler of a chain whose last link is the link and payload combined by
// the parallel-axis theorem.
TEST(BulletArmTest, PayloadWithProductsOfInertiaMatchesNewtonEulerOfTheCombinedChain) {
  ArmSpec spec;
  const Eigen::Vector3d axes[3] = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(),
                                   Eigen::Vector3d(1.0, 0.0, 1.0)};
  for (int i = 0; i < 3; ++i) {
    spec.links.push_back(LinkSpec{.mass = 1.0 + 0.3 * i,
                                  .length = 0.8 - 0.1 * i,
                                  .com_offset = 0.3 + 0.05 * i,
                                  .inertia_diag = Eigen::Vector3d(0.02, 0.15 + 0.1 * i, 0.2),
                                  .joint_axis = axes[i]});
  }
  spec.gravity = Eigen::Vector3d(0.5, -9.81, 1.0);
  Eigen::Matrix3d inertia;
  inertia << 0.05, 0.01, -0.02,  //
      0.01, 0.04, 0.005,         //
      -0.02, 0.005, 0.06;
  const PayloadSpec payload{.t = 0.0, .mass = 0.7, .com = Eigen::Vector3d(0.6, 0.1, -0.05),
                            .inertia = inertia};
  for (const JointType type : {JointType::kRevolute, JointType::kPrismatic}) {
  Chain built = ChainFromLinks(spec);
  built.links.back().type = type;
  Chain combined = built;
  ChainLink& last = combined.links.back();
  // Each body's inertia moved to the common COM c: I + m·(|d|²·1 − d·dᵀ), d = its COM − c.
  const Eigen::Vector3d c = (last.mass * last.com + payload.mass * payload.com) /
                            (last.mass + payload.mass);
  const auto moved = [&](const Eigen::Matrix3d& i, double mass, const Eigen::Vector3d& com) {
    const Eigen::Vector3d d = com - c;
    return Eigen::Matrix3d(i + mass * (d.dot(d) * Eigen::Matrix3d::Identity() - d * d.transpose()));
  };
  last.inertia =
      moved(last.inertia, last.mass, last.com) + moved(inertia, payload.mass, payload.com);
  last.mass += payload.mass;
  last.com = c;
  const ArmDynamics rnea(combined);
  auto arm = BulletArm::Create(built);
  ASSERT_TRUE(arm.ok()) << arm.status();
  ASSERT_TRUE((*arm)->SetPayload(&payload).ok());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  for (int trial = 0; trial < 8; ++trial) {
    const Eigen::Vector3d q(angle(rng), angle(rng), 0.3 * angle(rng));
    (*arm)->Reset(q, Eigen::Vector3d::Zero());
    EXPECT_LT(((*arm)->MassMatrix() - rnea.MassMatrix(q)).cwiseAbs().maxCoeff(), 1e-12)
        << "trial " << trial << (type == JointType::kPrismatic ? " (prismatic)" : "");
  }
  }
}

}  // namespace bullet_arm_test
}  // namespace armbench::scenes
