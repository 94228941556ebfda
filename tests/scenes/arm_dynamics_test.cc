#include "scenes/arm_dynamics.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <latch>
#include <numbers>
#include <random>
#include <thread>
#include <vector>

#include "tests/scenes/planar_arm3_model.h"

namespace armbench::scenes {
namespace arm_dynamics_test {

using testing::PlanarArm3;
using testing::TableIArm;

// Newton–Euler and the Lagrangian are two exact evaluations of the same equations; they differ
// only by rounding (entries O(10) N·m, a few dozen flops each: ~1e-14). 1e-9 leaves room for
// nothing but rounding.
constexpr double kExact = 1e-9;

TEST(ArmDynamicsTest, InverseDynamicsEqualsLagrangianMassCoriolisGravity) {
  const ArmSpec spec = TableIArm();
  const ArmDynamics rnea(spec);
  const auto data = rnea.MakeData();
  const PlanarArm3 lagrange = PlanarArm3::FromSpec(spec);
  ASSERT_EQ(rnea.dof(), 3);
  std::mt19937 rng(20240601);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  std::uniform_real_distribution<double> rate(-5.0, 5.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d q(angle(rng), angle(rng), angle(rng));
    const Eigen::Vector3d dq(rate(rng), rate(rng), rate(rng));
    const Eigen::Vector3d ddq(rate(rng), rate(rng), rate(rng));
    Eigen::VectorXd tau(3);
    rnea.InverseDynamics(*data, q, dq, ddq, tau);
    const Eigen::Vector3d expected =
        lagrange.Mass(q) * ddq + lagrange.Coriolis(q, dq) + lagrange.Gravity(q);
    EXPECT_LT((tau - expected).cwiseAbs().maxCoeff(), kExact) << "trial " << trial;

    // The three parts separately: G at rest, C q̇ + G without acceleration, M column by column.
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3);
    rnea.InverseDynamics(*data, q, zero, zero, tau);
    EXPECT_LT((tau - lagrange.Gravity(q)).cwiseAbs().maxCoeff(), kExact);
    rnea.InverseDynamics(*data, q, dq, zero, tau);
    EXPECT_LT((tau - lagrange.Coriolis(q, dq) - lagrange.Gravity(q)).cwiseAbs().maxCoeff(), kExact);
    EXPECT_LT((rnea.MassMatrix(q) - lagrange.Mass(q)).cwiseAbs().maxCoeff(), kExact);
  }
}

TEST(ArmDynamicsTest, MassMatrixIsSymmetricPositiveDefinite) {
  const ArmDynamics rnea(TableIArm());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d q(angle(rng), angle(rng), angle(rng));
    const Eigen::MatrixXd m = rnea.MassMatrix(q);
    EXPECT_LT((m - m.transpose()).cwiseAbs().maxCoeff(), kExact);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
}

// One link about z: τ = (I + m c²) q̈ + m g c cos q (gravity −y), and nothing from q̇.
TEST(ArmDynamicsTest, SinglePendulumClosedForm) {
  ArmSpec spec;
  spec.links.push_back(LinkSpec{.mass = 2.0,
                                .length = 1.2,
                                .com_offset = 0.4,
                                .inertia_diag = Eigen::Vector3d(0.3, 0.2, 0.1),
                                .joint_axis = Eigen::Vector3d::UnitZ()});
  const ArmDynamics rnea(spec);
  const auto data = rnea.MakeData();
  Eigen::VectorXd q(1), dq(1), ddq(1), tau(1);
  q << 0.7;
  dq << 3.0;
  ddq << -1.5;
  rnea.InverseDynamics(*data, q, dq, ddq, tau);
  const double expected = (0.1 + 2.0 * 0.4 * 0.4) * -1.5 + 2.0 * 9.81 * 0.4 * std::cos(0.7);
  EXPECT_NEAR(tau[0], expected, kExact);
}

// The base orientation rotates gravity into the base frame: a base turned +90° about z makes
// link 0 point along world +y at q = 0, where a single pendulum feels no gravity torque; and
// q = −π/2 brings it back to horizontal (torque m g c).
TEST(ArmDynamicsTest, BaseOrientationRotatesTheChain) {
  ArmSpec spec;
  spec.links.push_back(LinkSpec{.mass = 1.0, .length = 1.0, .com_offset = 0.5});
  const double h = std::sqrt(0.5);
  spec.base_orientation = Eigen::Vector4d(0.0, 0.0, h, h);  // (x, y, z, w): +90° about z
  const ArmDynamics rnea(spec);
  const auto data = rnea.MakeData();
  Eigen::VectorXd q(1), zero = Eigen::VectorXd::Zero(1), tau(1);
  q << 0.0;
  rnea.InverseDynamics(*data, q, zero, zero, tau);
  EXPECT_NEAR(tau[0], 0.0, kExact);
  q << -std::numbers::pi / 2;
  rnea.InverseDynamics(*data, q, zero, zero, tau);
  EXPECT_NEAR(tau[0], 9.81 * 0.5, kExact);
}

// A joint axis that is not unit length is the same axis.
TEST(ArmDynamicsTest, JointAxisIsNormalised) {
  ArmSpec unit = TableIArm();
  ArmSpec scaled = unit;
  for (LinkSpec& link : scaled.links) link.joint_axis *= 3.0;
  const ArmDynamics a(unit), b(scaled);
  const auto data_a = a.MakeData(), data_b = b.MakeData();
  const Eigen::Vector3d q(0.3, -0.2, 1.1), dq(1.0, 2.0, -0.5), ddq(0.1, 0.2, 0.3);
  Eigen::VectorXd ta(3), tb(3);
  a.InverseDynamics(*data_a, q, dq, ddq, ta);
  b.InverseDynamics(*data_b, q, dq, ddq, tb);
  EXPECT_LT((ta - tb).cwiseAbs().maxCoeff(), kExact);
}

// The model is immutable: threads evaluating one ArmDynamics at once, each with its own Data,
// give the bits one thread gives (a shared scratch would mix their links' frames).
TEST(ArmDynamicsTest, OneModelServesSeveralThreadsEachWithItsOwnData) {
  const ArmDynamics rnea(TableIArm());
  constexpr int kThreads = 4, kTrials = 2000;
  const auto state = [](int thread, int trial) {
    const double x = 0.001 * trial + thread;
    return std::array<Eigen::Vector3d, 3>{Eigen::Vector3d(std::sin(x), std::cos(2 * x), x),
                                          Eigen::Vector3d(1 - x, 0.5 * x, -x),
                                          Eigen::Vector3d(x * x, -2.0, std::sin(3 * x))};
  };
  std::vector<std::vector<Eigen::VectorXd>> concurrent(kThreads);
  std::latch start(kThreads);
  std::vector<std::thread> threads;
  for (int k = 0; k < kThreads; ++k) {
    threads.emplace_back([&, k] {
      const auto data = rnea.MakeData();
      Eigen::VectorXd tau(3);
      start.arrive_and_wait();
      for (int trial = 0; trial < kTrials; ++trial) {
        const auto [q, dq, ddq] = state(k, trial);
        rnea.InverseDynamics(*data, q, dq, ddq, tau);
        concurrent[static_cast<std::size_t>(k)].push_back(tau);
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  const auto data = rnea.MakeData();
  Eigen::VectorXd tau(3);
  for (int k = 0; k < kThreads; ++k) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const auto [q, dq, ddq] = state(k, trial);
      rnea.InverseDynamics(*data, q, dq, ddq, tau);
      ASSERT_EQ(concurrent[static_cast<std::size_t>(k)][static_cast<std::size_t>(trial)], tau)
          << "thread " << k << " trial " << trial;
    }
  }
}

}  // namespace arm_dynamics_test
}  // namespace armbench::scenes
