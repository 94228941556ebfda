#include "controllers/core_function.h"

#include <gtest/gtest.h>

#include <cmath>

namespace armbench::controllers::core_function_test {
namespace {

// A concrete state with round norms: ‖q‖ = 0.5, ‖q̇‖ = 2, ‖ė‖ = 0.5, ‖s‖ = 5.
struct State {
  Eigen::VectorXd q{{0.3, -0.4}};
  Eigen::VectorXd dq{{1.2, 1.6}};
  Eigen::VectorXd de{{0.3, 0.4}};
  Eigen::VectorXd s{{3.0, 4.0}};
};
constexpr double kLambda1 = 20.0;

TEST(CoreFunctionTest, RobotFormMatchesSectionVWithSTerm) {
  const State x;
  // ‖Φ‖ = 20·0.5 = 10; φ*_f = 4 + 2·0.5 + 2 + 0.5 + 1 = 8.5; φ = 10 + 8.5 + 1 + ½·2·5 = 24.5.
  const CoreFunctionParams p{CoreFunctionKind::kRobot, true};
  EXPECT_DOUBLE_EQ(CoreFunction(p, kLambda1, x.q, x.dq, x.de, x.s), 24.5);
}

TEST(CoreFunctionTest, RobotFormWithoutSTermIsSongHuangCoreFunction) {
  const State x;
  const CoreFunctionParams p{CoreFunctionKind::kRobot, false};
  EXPECT_DOUBLE_EQ(CoreFunction(p, kLambda1, x.q, x.dq, x.de, x.s), 19.5);
}

TEST(CoreFunctionTest, MimoFormMatchesSectionIVWithUnitPhi1Phi2) {
  const State x;
  // φ*_f = 0.5·2 + 2 + 1 = 4; φ = (10 + 4 + 1) + ½·5 = 17.5.
  const CoreFunctionParams with{CoreFunctionKind::kMimo, true};
  const CoreFunctionParams without{CoreFunctionKind::kMimo, false};
  EXPECT_DOUBLE_EQ(CoreFunction(with, kLambda1, x.q, x.dq, x.de, x.s), 17.5);
  EXPECT_DOUBLE_EQ(CoreFunction(without, kLambda1, x.q, x.dq, x.de, x.s), 15.0);
}

TEST(CoreFunctionTest, RobotFormMatchesFormulaForThreeJoints) {
  const Eigen::VectorXd q{{0.5, 0.1, 0.12}}, dq{{-0.3, 0.7, 0.2}}, de{{0.05, -0.2, 0.4}},
      s{{1.1, -0.6, 2.3}};
  const double lambda1 = 7.0;
  const double nq = std::sqrt(0.25 + 0.01 + 0.0144);
  const double ndq = std::sqrt(0.09 + 0.49 + 0.04);
  const double nphi = lambda1 * std::sqrt(0.0025 + 0.04 + 0.16);
  const double ns = std::sqrt(1.21 + 0.36 + 5.29);
  const double expected = nphi + (ndq * ndq + ndq * nq + ndq + nq + 1.0) + 1.0 + 0.5 * ndq * ns;
  EXPECT_NEAR(CoreFunction({CoreFunctionKind::kRobot, true}, lambda1, q, dq, de, s), expected,
              1e-12 * expected);
}

TEST(CoreFunctionTest, IsAtLeastTwoAtRest) {
  // q = q̇ = ė = s = 0: φ = φ*_f + 1 = 2 in both forms, so φ‖s‖ + ν > 0 whenever s ≠ 0.
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
  EXPECT_DOUBLE_EQ(CoreFunction({CoreFunctionKind::kRobot, true}, kLambda1, z, z, z, z), 2.0);
  EXPECT_DOUBLE_EQ(CoreFunction({CoreFunctionKind::kMimo, true}, kLambda1, z, z, z, z), 2.0);
}

TEST(CoreFunctionTest, STermOffMakesPhiIndependentOfS) {
  const State x;
  const Eigen::VectorXd big_s{{300.0, -400.0}};
  for (CoreFunctionKind kind : {CoreFunctionKind::kRobot, CoreFunctionKind::kMimo}) {
    const CoreFunctionParams off{kind, false};
    const CoreFunctionParams on{kind, true};
    EXPECT_EQ(CoreFunction(off, kLambda1, x.q, x.dq, x.de, x.s),
              CoreFunction(off, kLambda1, x.q, x.dq, x.de, big_s));
    EXPECT_LT(CoreFunction(on, kLambda1, x.q, x.dq, x.de, x.s),
              CoreFunction(on, kLambda1, x.q, x.dq, x.de, big_s));
  }
}

TEST(CoreFunctionTest, NamesRoundTripAndUnknownNameListsKnownOnes) {
  for (CoreFunctionKind kind : {CoreFunctionKind::kRobot, CoreFunctionKind::kMimo}) {
    auto parsed = ParseCoreFunctionKind(CoreFunctionName(kind));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, kind);
  }
  EXPECT_EQ(CoreFunctionName(CoreFunctionKind::kRobot), "robot");
  EXPECT_EQ(CoreFunctionName(CoreFunctionKind::kMimo), "mimo");
  auto bad = ParseCoreFunctionKind("lagrange");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.status().message(), "unknown core function \"lagrange\"; known: robot, mimo");
}

}  // namespace
}  // namespace armbench::controllers::core_function_test
