#include "controllers/open_loop.h"

#include <gtest/gtest.h>

#include <cmath>

namespace armbench::controllers::open_loop_test {
namespace {

TEST(OpenLoopTest, DefaultProfileIsZeroTorqueAndDeclaresNoSignals) {
  auto c = OpenLoop::Create(3);
  ASSERT_TRUE(c.ok());
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(3), q{{1.0, 2.0, 3.0}};
  Eigen::VectorXd u = Eigen::VectorXd::Constant(3, 7.0);
  (*c)->compute({0.5, q, q, z, z, z}, 1e-3, u, {});
  EXPECT_TRUE(u.isZero(0.0));
  EXPECT_TRUE((*c)->states().empty());  // no filtered error, no adaptive state
  EXPECT_EQ((*c)->dof(), 3);
}

TEST(OpenLoopTest, ProfileIsEvaluatedAtTheMeasurementTime) {
  auto c = OpenLoop::Create(2, [](double t, Eigen::Ref<Eigen::VectorXd> u) {
    u(0) = std::sin(t);
    u(1) = 2.0 * t;
  });
  ASSERT_TRUE(c.ok());
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
  Eigen::VectorXd u(2);
  (*c)->compute({1.25, z, z, z, z, z}, 1e-3, u, {});
  EXPECT_DOUBLE_EQ(u(0), std::sin(1.25));
  EXPECT_DOUBLE_EQ(u(1), 2.5);
}

TEST(OpenLoopTest, RefusesZeroJoints) {
  auto c = OpenLoop::Create(0);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(c.status().message(), "m: must be >= 1, got 0");
}

}  // namespace
}  // namespace armbench::controllers::open_loop_test
