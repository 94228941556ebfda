#include "scenes/mimo_plant.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/status/status.h"
#include "scenes/fault_model.h"
#include "scenes/plant_factory.h"

namespace armbench::scenes::alloc_count {
extern std::atomic<long long> g_new_calls;  // expression_test.cc
}  // namespace armbench::scenes::alloc_count

namespace armbench::scenes {
namespace {

using ::testing::ElementsAre;
using ::testing::StartsWith;

class ConstantDisturbance final : public Disturbance {
 public:
  explicit ConstantDisturbance(Eigen::Vector2d d) : d_(d) {}
  void Evaluate(double, const Eigen::Ref<const Eigen::VectorXd>&,
                const Eigen::Ref<const Eigen::VectorXd>&,
                Eigen::Ref<Eigen::VectorXd> out) override {
    out = d_;
  }

 private:
  Eigen::Vector2d d_;
};

// The paper's d = [0.05·x11·x21·sin t; 0.05·x12·x22·sin t], recording where it was called.
class PaperDisturbance final : public Disturbance {
 public:
  void Evaluate(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& dq,
                Eigen::Ref<Eigen::VectorXd> out) override {
    out[0] = 0.05 * q[0] * dq[0] * std::sin(t);
    out[1] = 0.05 * q[1] * dq[1] * std::sin(t);
    if (record) {
      times.push_back(t);
      states.push_back(Eigen::Vector4d(q[0], q[1], dq[0], dq[1]));
    }
  }
  bool record{false};
  std::vector<double> times;
  std::vector<Eigen::Vector4d> states;
};

TEST(PaperMimo2PlantTest, AccelerationEqualsThePapersFormulasAtAHandPickedState) {
  PaperMimo2Plant plant;
  const double t = 0.9;
  const Eigen::Vector2d x1(0.3, -0.7), x2(1.1, 0.4), u(0.5, -1.2);
  ConstantDisturbance d(Eigen::Vector2d(0.01, -0.02));
  Eigen::Vector2d a;
  plant.Acceleration(t, x1, x2, u, &d, a);
  // f + g·u + d, evaluated separately (Python, double precision) from
  //   f = [0.5·x21·sin x11; 0.6·x22·tanh x21],
  //   g = [2+0.1cos t, 2+0.1cos(x11·x21); 2+0.1sin(x12·x22), 3+0.1sin t].
  EXPECT_NEAR(a[0], -1.3099084691461365, 1e-14);
  EXPECT_NEAR(a[1], -2.5356972463609524, 1e-14);

  // Without disturbance d = 0; with u = 0 only f remains.
  plant.Acceleration(t, x1, x2, Eigen::Vector2d::Zero(), nullptr, a);
  EXPECT_NEAR(a[0], 0.5 * 1.1 * std::sin(0.3), 1e-15);
  EXPECT_NEAR(a[1], 0.6 * 0.4 * std::tanh(1.1), 1e-15);
}

TEST(PaperMimo2PlantTest, InputGainIsNotSignFlippedByThePlant) {
  // b is applied by the fault model; the plant's g stays the paper's g (g11 = 2 + 0.1 cos t > 0).
  PaperMimo2Plant plant;
  Eigen::Vector2d a;
  plant.Acceleration(0.0, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
                     Eigen::Vector2d(1.0, 0.0), nullptr, a);
  EXPECT_DOUBLE_EQ(a[0], 2.1);
  EXPECT_DOUBLE_EQ(a[1], 2.0);
}

TEST(PaperMimo2PlantTest, InputGainIsThePapersGAtTheCurrentState) {
  PaperMimo2Plant plant;
  const Eigen::Vector2d x1(0.3, -0.7), x2(1.1, 0.4);
  plant.Reset(x1, x2);
  Eigen::MatrixXd g(2, 2);
  ASSERT_TRUE(plant.InputGain(0.9, g));
  EXPECT_DOUBLE_EQ(g(0, 0), 2 + 0.1 * std::cos(0.9));
  EXPECT_DOUBLE_EQ(g(0, 1), 2 + 0.1 * std::cos(0.3 * 1.1));
  EXPECT_DOUBLE_EQ(g(1, 0), 2 + 0.1 * std::sin(-0.7 * 0.4));
  EXPECT_DOUBLE_EQ(g(1, 1), 3 + 0.1 * std::sin(0.9));
  EXPECT_FALSE(plant.has_mass_matrix());
}

TEST(PaperMimo2PlantTest, ResetSetsTheState) {
  PaperMimo2Plant plant;
  EXPECT_EQ(plant.dof(), 2);
  plant.Reset(Eigen::Vector2d(0.2, 0.1), Eigen::Vector2d(-1.0, 3.0));
  EXPECT_EQ(plant.q(), Eigen::Vector2d(0.2, 0.1));
  EXPECT_EQ(plant.dq(), Eigen::Vector2d(-1.0, 3.0));
}

TEST(PaperMimo2PlantTest, DisturbanceIsEvaluatedAtEveryRk4Stage) {
  PaperMimo2Plant plant;
  plant.Reset(Eigen::Vector2d(0.2, 0.1), Eigen::Vector2d(0.5, -0.5));
  PaperDisturbance d;
  d.record = true;
  const double t = 1.0, h = 0.01;
  plant.Step(t, h, Eigen::Vector2d(0.3, -0.2), &d);
  ASSERT_EQ(d.times.size(), 4u);
  EXPECT_THAT(d.times, ElementsAre(t, t + h / 2, t + h / 2, t + h));
  EXPECT_EQ(d.states[0], Eigen::Vector4d(0.2, 0.1, 0.5, -0.5));  // stage 1 at the current state
  EXPECT_NE(d.states[1], d.states[2]);                           // stages 2, 3 differ
}

// Integrates 1 s from the paper's x(0) under a constant input (u_a is held per step, so a
// time-varying input would be first order) with the paper's t-dependent g and d.
Eigen::Vector4d Integrate(double dt) {
  PaperMimo2Plant plant;
  plant.Reset(Eigen::Vector2d(0.2, 0.1), Eigen::Vector2d(0.0, 0.0));
  PaperDisturbance d;
  const Eigen::Vector2d u(0.3, -0.2);
  const int n = static_cast<int>(std::lround(1.0 / dt));
  for (int i = 0; i < n; ++i) plant.Step(i * dt, dt, u, &d);
  return Eigen::Vector4d(plant.q()[0], plant.q()[1], plant.dq()[0], plant.dq()[1]);
}

TEST(PaperMimo2PlantTest, Rk4ErrorFallsSixteenfoldWhenTheStepHalves) {
  const Eigen::Vector4d exact = Integrate(0.02 / 256);
  const double e1 = (Integrate(0.02) - exact).norm();
  const double e2 = (Integrate(0.01) - exact).norm();
  const double e3 = (Integrate(0.005) - exact).norm();
  const double order12 = std::log2(e1 / e2), order23 = std::log2(e2 / e3);
  RecordProperty("order_20ms_10ms", std::to_string(order12));
  RecordProperty("order_10ms_5ms", std::to_string(order23));
  EXPECT_GT(e3, 1e-14) << "errors must stay above rounding for the ratio to mean anything";
  EXPECT_NEAR(order12, 4.0, 0.3) << "e(20ms) = " << e1 << ", e(10ms) = " << e2;
  EXPECT_NEAR(order23, 4.0, 0.3) << "e(10ms) = " << e2 << ", e(5ms) = " << e3;
}

TEST(PaperMimo2PlantTest, StepWithFaultModelDisturbanceDoesNotAllocate) {
  FaultScenarioSpec spec;
  spec.disturbances = {"0.05*q1*dq1*sin(t)", "0.05*q2*dq2*sin(t)"};
  absl::StatusOr<std::unique_ptr<FaultModel>> faults = FaultModel::Create(spec, 2);
  ASSERT_TRUE(faults.ok()) << faults.status();
  PaperMimo2Plant plant;
  plant.Reset(Eigen::Vector2d(0.2, 0.1), Eigen::Vector2d::Zero());
  const Eigen::VectorXd u = Eigen::Vector2d(0.3, -0.2);
  const long long before = alloc_count::g_new_calls.load();
  for (int i = 0; i < 1000; ++i) plant.Step(i * 1e-4, 1e-4, u, faults->get());
  const long long after = alloc_count::g_new_calls.load();
  EXPECT_EQ(after - before, 0);
  EXPECT_TRUE(plant.q().allFinite());
}

TEST(PlantFactoryTest, PaperMimo2SceneBuildsAtItsInitialState) {
  SceneSpec scene;
  scene.kind = SceneKind::kPaperMimo2;
  scene.q0 = Eigen::Vector2d(0.2, 0.1);
  scene.dq0 = Eigen::Vector2d(0.0, -0.3);
  absl::StatusOr<int> m = SceneDof(scene);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(*m, 2);
  absl::StatusOr<std::unique_ptr<Plant>> plant = CreatePlant(scene);
  ASSERT_TRUE(plant.ok()) << plant.status();
  EXPECT_EQ((*plant)->dof(), 2);
  EXPECT_EQ((*plant)->q(), scene.q0);
  EXPECT_EQ((*plant)->dq(), scene.dq0);
  EXPECT_EQ((*plant)->nominal_model(), nullptr);
}

TEST(PlantFactoryTest, OmittedInitialVelocityStartsThePlantAtRest) {
  SceneSpec scene;
  scene.kind = SceneKind::kPaperMimo2;
  scene.q0 = Eigen::Vector2d(0.2, 0.1);
  absl::StatusOr<std::unique_ptr<Plant>> plant = CreatePlant(scene);
  ASSERT_TRUE(plant.ok()) << plant.status();
  EXPECT_EQ((*plant)->dq(), Eigen::Vector2d::Zero());
  // A dq0 given with the wrong size is still refused, naming the size the plant needs.
  scene.dq0 = Eigen::Vector3d::Zero();
  plant = CreatePlant(scene);
  ASSERT_FALSE(plant.ok());
  EXPECT_THAT(std::string(plant.status().message()),
              StartsWith("scene.dq0: 3 values for a 2-joint"));
}

TEST(PlantFactoryTest, InitialStateOfWrongSizeOrNotFiniteIsRefused) {
  SceneSpec scene;
  scene.kind = SceneKind::kPaperMimo2;
  scene.q0 = Eigen::Vector3d(0.2, 0.1, 0.0);
  scene.dq0 = Eigen::Vector2d::Zero();
  absl::StatusOr<std::unique_ptr<Plant>> plant = CreatePlant(scene);
  ASSERT_FALSE(plant.ok());
  EXPECT_EQ(plant.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(plant.status().message()),
              StartsWith("scene.q0: 3 values for a 2-joint"));

  scene.q0 = Eigen::Vector2d(0.2, 0.1);
  scene.dq0 = Eigen::Vector2d(0.0, std::numeric_limits<double>::quiet_NaN());
  plant = CreatePlant(scene);
  ASSERT_FALSE(plant.ok());
  EXPECT_THAT(std::string(plant.status().message()), StartsWith("scene.dq0[1]: must be finite"));
}

TEST(PlantFactoryTest, ArmWithoutLinksIsRefused) {
  SceneSpec scene;
  scene.kind = SceneKind::kArm;
  absl::StatusOr<int> m = SceneDof(scene);
  ASSERT_FALSE(m.ok());
  EXPECT_THAT(std::string(m.status().message()), StartsWith("scene.arm.links: "));
  EXPECT_FALSE(CreatePlant(scene).ok());
}

}  // namespace
}  // namespace armbench::scenes
