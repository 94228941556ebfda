#include "controllers/sliding_mode.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>

namespace armbench::controllers::sliding_mode_test {
namespace {

// A 2-joint model with every term of τ = M(q)q̈ + C(q,q̇)q̇ + G(q) non-trivial:
// M = [[2 + cos q2, 0.3], [0.3, 1]], C(q,q̇)q̇ = (0.5·q̇1·q̇2, −0.2·q̇1²), G = (3·cos q1, −sin q2).
class TwoLink final : public ArmModel {
 public:
  int dof() const override { return 2; }
  void InverseDynamics(Data& /*none*/, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& dq,
                       const Eigen::Ref<const Eigen::VectorXd>& ddq,
                       Eigen::Ref<Eigen::VectorXd> tau) const override {
    tau = Mass(q) * ddq + Coriolis(dq) + Gravity(q);
  }
  static Eigen::Matrix2d Mass(const Eigen::VectorXd& q) {
    return (Eigen::Matrix2d() << 2.0 + std::cos(q[1]), 0.3, 0.3, 1.0).finished();
  }
  static Eigen::Vector2d Coriolis(const Eigen::VectorXd& dq) {
    return {0.5 * dq[0] * dq[1], -0.2 * dq[0] * dq[0]};
  }
  static Eigen::Vector2d Gravity(const Eigen::VectorXd& q) {
    return {3.0 * std::cos(q[0]), -std::sin(q[1])};
  }
};

TEST(SlidingModeTest, OneStepIsTheLawsEquation) {
  const TwoLink model;
  const SlidingModeParams p{.lambda = 5.0, .k = 40.0, .phi = 0.2};
  auto c = SlidingMode::Create(p, &model);
  ASSERT_TRUE(c.ok()) << c.status();
  const Eigen::VectorXd q{{0.4, -0.3}}, dq{{0.7, 0.1}};
  const Eigen::VectorXd q_d{{0.35, 0.0}}, dq_d{{0.65, 0.2}}, ddq_d{{-1.0, 2.0}};
  Eigen::VectorXd u(2), s(2);
  (*c)->compute({0.3, q, dq, q_d, dq_d, ddq_d}, 1e-3, u, std::span<double>(s.data(), 2));

  // e = (0.05, −0.3), ė = (0.05, −0.1): s = ė + λe = (0.3, −1.6); s1/Φ = 1.5 and s2/Φ = −8
  // are both outside the layer, so sat = (1, −1). Then one joint inside the layer below.
  const Eigen::Vector2d e = q - q_d, de = dq - dq_d;
  const Eigen::Vector2d s_expected = de + p.lambda * e;
  EXPECT_NEAR(s[0], 0.3, 1e-12);
  EXPECT_NEAR(s[1], -1.6, 1e-12);
  const Eigen::Vector2d sat{1.0, -1.0};
  // u = M̂(q)(q̈_d − λė) + Ĉq̇ + Ĝ − K·sat(s/Φ), written out from the model's terms.
  const Eigen::Vector2d expected = TwoLink::Mass(q) * (ddq_d - p.lambda * de) +
                                   TwoLink::Coriolis(dq) + TwoLink::Gravity(q) - p.k * sat;
  EXPECT_NEAR((s - s_expected).norm(), 0.0, 1e-12);
  EXPECT_NEAR(u[0], expected[0], 1e-12);
  EXPECT_NEAR(u[1], expected[1], 1e-12);

  // Inside the layer the switching term is linear: s = (0.05, −0.1) + 5·(0.01, 0) = (0.1, −0.1),
  // s/Φ = (0.5, −0.5).
  const Eigen::VectorXd q_in{{0.36, 0.0}};
  (*c)->compute({0.3, q_in, dq, q_d, dq_d, ddq_d}, 1e-3, u, std::span<double>(s.data(), 2));
  const Eigen::Vector2d de_in = dq - dq_d;
  const Eigen::Vector2d inside = TwoLink::Mass(q_in) * (ddq_d - p.lambda * de_in) +
                                 TwoLink::Coriolis(dq) + TwoLink::Gravity(q_in) -
                                 p.k * Eigen::Vector2d(0.5, -0.5);
  EXPECT_NEAR(u[0], inside[0], 1e-12);
  EXPECT_NEAR(u[1], inside[1], 1e-12);
}

TEST(SlidingModeTest, OnTheSurfaceWithAPerfectModelItIsTheNominalInverseDynamics) {
  const TwoLink model;
  auto c = SlidingMode::Create(SlidingModeParams{}, &model);
  ASSERT_TRUE(c.ok());
  const Eigen::VectorXd q{{0.2, 0.1}}, dq{{-0.4, 0.3}}, ddq_d{{0.5, -0.5}};
  Eigen::VectorXd u(2), s(2), tau(2);
  // e = ė = 0: s = 0, sat = 0
  (*c)->compute({0.0, q, dq, q, dq, ddq_d}, 1e-3, u, std::span<double>(s.data(), 2));
  model.InverseDynamics(*model.MakeData(), q, dq, ddq_d, tau);
  EXPECT_EQ(s, Eigen::VectorXd::Zero(2));
  EXPECT_NEAR((u - tau).norm(), 0.0, 1e-12);
}

TEST(SlidingModeValidateTest, RefusesBadParametersAndAMissingModel) {
  const TwoLink model;
  const base::FieldPath path = base::FieldPath().Field("controller").Field("sliding_mode");
  EXPECT_TRUE(Validate(SlidingModeParams{}, path).ok());
  EXPECT_EQ(Validate(SlidingModeParams{.lambda = 0.0}, path).message(),
            "controller.sliding_mode.lambda: must be > 0, got 0");
  EXPECT_EQ(Validate(SlidingModeParams{.k = -1.0}, path).message(),
            "controller.sliding_mode.k: must be > 0, got -1");
  EXPECT_EQ(
      Validate(SlidingModeParams{.phi = std::numeric_limits<double>::quiet_NaN()}, path).message(),
      "controller.sliding_mode.phi: must be finite, got nan");
  EXPECT_EQ(SlidingMode::Create(SlidingModeParams{.phi = 0.0}, &model, path).status().message(),
            "controller.sliding_mode.phi: must be > 0, got 0");
  auto none = SlidingMode::Create(SlidingModeParams{}, nullptr, path);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(none.status().message(),
            "controller.sliding_mode: needs the plant's nominal rigid-body model (an arm "
            "scene); this plant has none");
}

}  // namespace
}  // namespace armbench::controllers::sliding_mode_test
