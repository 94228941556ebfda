#include "controllers/pd.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

namespace armbench::controllers::pd_test {
namespace {

struct Sample {
  double t{0.4};
  Eigen::VectorXd q{{0.3, -0.1}}, dq{{0.2, 0.5}};
  Eigen::VectorXd q_ref{{0.1, 0.1}}, dq_ref{{-0.3, 0.5}}, ddq_ref{{1.5, -2.0}};
  ControlInput input() const { return {t, q, dq, q_ref, dq_ref, ddq_ref}; }
};

// No filtered error, no adaptive state: the law declares no signals, so its records have none.
void ExpectNoSignalsOfItsOwn(const Controller& c) { EXPECT_TRUE(c.states().empty()); }

TEST(PdTest, ComputeIsMinusKpErrorMinusKdErrorRate) {
  auto c = Pd::Create(PdParams{400.0, 40.0}, 2);
  ASSERT_TRUE(c.ok());
  const Sample x;
  Eigen::VectorXd u(2);
  (*c)->compute(x.input(), 1e-3, u, {});
  // e = (0.2, −0.2), ė = (0.5, 0): u = (−80 − 20, 80 − 0).
  EXPECT_NEAR(u(0), -100.0, 1e-12);
  EXPECT_NEAR(u(1), 80.0, 1e-12);
  ExpectNoSignalsOfItsOwn(**c);
  EXPECT_EQ((*c)->dof(), 2);
}

TEST(PdValidateTest, RefusesNonPositiveKpNegativeKdAndZeroJoints) {
  EXPECT_TRUE(Validate(PdParams{}).ok());
  EXPECT_TRUE(Validate(PdParams{1.0, 0.0}).ok());  // kd ≥ 0: P control is allowed
  EXPECT_EQ(Validate(PdParams{-1.0, 1.0}).message(), "kp: must be > 0, got -1");
  EXPECT_EQ(Validate(PdParams{-1.0, 1.0}).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Validate(PdParams{1.0, -1.0}).message(), "kd: must be >= 0, got -1");
  EXPECT_EQ(Validate(PdParams{1.0, std::nan("")}).message(), "kd: must be finite, got nan");
  EXPECT_EQ(Pd::Create(PdParams{0.0, 1.0}, 2).status().message(), "kp: must be > 0, got 0");
  EXPECT_EQ(Pd::Create(PdParams{}, 0).status().message(), "m: must be >= 1, got 0");
}

// A tiny arm: M = [[2, 0.5], [0.5, 1]], C(q, q̇)q̇ = 0.3·q̇₁·q̇ (any velocity term will do),
// G(q) = [9.81·cos q₁; 2·sin q₂].
class FakeArm final : public ArmModel {
 public:
  int dof() const override { return 2; }
  void InverseDynamics(Data& /*none*/, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& dq,
                       const Eigen::Ref<const Eigen::VectorXd>& ddq,
                       Eigen::Ref<Eigen::VectorXd> tau) const override {
    tau(0) = 2.0 * ddq(0) + 0.5 * ddq(1) + 0.3 * dq(0) * dq(0) + 9.81 * std::cos(q(0));
    tau(1) = 0.5 * ddq(0) + 1.0 * ddq(1) + 0.3 * dq(0) * dq(1) + 2.0 * std::sin(q(1));
  }
  // The plant's forward dynamics, q̈ = M⁻¹(τ − Cq̇ − G).
  Eigen::Vector2d ForwardDynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                  const Eigen::VectorXd& tau) const {
    Eigen::Matrix2d m;
    m << 2.0, 0.5, 0.5, 1.0;
    const Eigen::Vector2d bias(0.3 * dq(0) * dq(0) + 9.81 * std::cos(q(0)),
                               0.3 * dq(0) * dq(1) + 2.0 * std::sin(q(1)));
    return m.inverse() * (tau - bias);
  }
};

TEST(ComputedTorqueTest, ComputeIsInverseDynamicsOfReferencePlusPdAcceleration) {
  const FakeArm arm;
  auto c = ComputedTorque::Create(ComputedTorqueParams{25.0, 10.0}, &arm);
  ASSERT_TRUE(c.ok()) << c.status();
  const Sample x;
  Eigen::VectorXd u(2);
  (*c)->compute(x.input(), 1e-3, u, {});
  // q̈_cmd = q̈_d − 25·e − 10·ė with e = (0.2, −0.2), ė = (0.5, 0): (1.5 − 5 − 5, −2 + 5) =
  // (−8.5, 3).
  const double a0 = -8.5, a1 = 3.0;
  EXPECT_NEAR(u(0), 2.0 * a0 + 0.5 * a1 + 0.3 * 0.04 + 9.81 * std::cos(0.3), 1e-12);
  EXPECT_NEAR(u(1), 0.5 * a0 + 1.0 * a1 + 0.3 * 0.2 * 0.5 + 2.0 * std::sin(-0.1), 1e-12);
  ExpectNoSignalsOfItsOwn(**c);
  EXPECT_EQ((*c)->dof(), 2);
}

TEST(ComputedTorqueTest, OnItsExactModelTheErrorObeysTheLinearPdDynamics) {
  // ë = −kp·e − kd·ė exactly when the model is the plant.
  const FakeArm arm;
  auto c = ComputedTorque::Create(ComputedTorqueParams{25.0, 10.0}, &arm);
  ASSERT_TRUE(c.ok());
  const Sample x;
  Eigen::VectorXd u(2);
  (*c)->compute(x.input(), 1e-3, u, {});
  const Eigen::Vector2d ddq = arm.ForwardDynamics(x.q, x.dq, u);
  const Eigen::Vector2d e = x.q - x.q_ref, de = x.dq - x.dq_ref;
  const Eigen::Vector2d dde = ddq - x.ddq_ref;
  EXPECT_NEAR(dde(0), -25.0 * e(0) - 10.0 * de(0), 1e-12);
  EXPECT_NEAR(dde(1), -25.0 * e(1) - 10.0 * de(1), 1e-12);
}

TEST(ComputedTorqueValidateTest, RefusesNullModelAndBadGains) {
  auto null_model = ComputedTorque::Create(ComputedTorqueParams{}, nullptr);
  ASSERT_FALSE(null_model.ok());
  EXPECT_EQ(null_model.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(null_model.status().message(), "model: must not be null");
  const FakeArm arm;
  EXPECT_EQ(ComputedTorque::Create(ComputedTorqueParams{-1.0, 1.0}, &arm).status().message(),
            "kp: must be > 0, got -1");
  EXPECT_EQ(ComputedTorque::Create(ComputedTorqueParams{1.0, -1.0}, &arm).status().message(),
            "kd: must be >= 0, got -1");
  EXPECT_TRUE(Validate(ComputedTorqueParams{}).ok());
}

}  // namespace
}  // namespace armbench::controllers::pd_test
