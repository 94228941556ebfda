#include "scenes/reference.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace armbench::scenes {
namespace {

using ::testing::StartsWith;

constexpr double kPi = std::numbers::pi;
constexpr double kEps = std::numeric_limits<double>::epsilon();

std::unique_ptr<Reference> CreateOrDie(const ReferenceSpec& spec, int m) {
  absl::StatusOr<std::unique_ptr<Reference>> ref = Reference::Create(spec, m);
  EXPECT_TRUE(ref.ok()) << ref.status();
  return ref.ok() ? *std::move(ref) : nullptr;
}

std::string CreateError(const ReferenceSpec& spec, int m) {
  absl::StatusOr<std::unique_ptr<Reference>> ref = Reference::Create(spec, m);
  if (ref.ok()) return "(created)";
  EXPECT_EQ(ref.status().code(), absl::StatusCode::kInvalidArgument);
  return std::string(ref.status().message());
}

// The robot study's q_d = [0.5 + 0.5 sin t; 0.5 − 0.5 cos t; 0.5 − 0.5 sin t] as sinusoids.
ReferenceSpec RobotReference() {
  ReferenceSpec spec;
  spec.kind = ReferenceSpec::Kind::kSinusoid;
  spec.sinusoids = {{0.5, 0.5, 1.0, 0.0}, {0.5, 0.5, 1.0, -kPi / 2}, {0.5, 0.5, 1.0, kPi}};
  return spec;
}

TEST(ReferenceTest, SinusoidMatchesThePapersTrajectoryAndItsDerivatives) {
  auto ref = CreateOrDie(RobotReference(), 3);
  ASSERT_NE(ref, nullptr);
  Eigen::VectorXd q(3), dq(3), ddq(3);
  for (double t : {0.0, 0.3, 1.0, 5.0, 19.7}) {
    ASSERT_TRUE(ref->Evaluate(t, q, dq, ddq));
    const double s = std::sin(t), c = std::cos(t);
    // The phases −π/2, π are rounded and ωt + φ rounds at |t| ≈ 20 to ~2e-15: allow 1e-14.
    const double tol = 1e-14;
    EXPECT_NEAR(q[0], 0.5 + 0.5 * s, tol);
    EXPECT_NEAR(q[1], 0.5 - 0.5 * c, tol);
    EXPECT_NEAR(q[2], 0.5 - 0.5 * s, tol);
    EXPECT_NEAR(dq[0], 0.5 * c, tol);
    EXPECT_NEAR(dq[1], 0.5 * s, tol);
    EXPECT_NEAR(dq[2], -0.5 * c, tol);
    EXPECT_NEAR(ddq[0], -0.5 * s, tol);
    EXPECT_NEAR(ddq[1], 0.5 * c, tol);
    EXPECT_NEAR(ddq[2], 0.5 * s, tol);
  }
}

TEST(ReferenceTest, SinusoidDerivativesAgreeWithCentralDifferences) {
  // A generic sinusoid (ω ≠ 1, φ ≠ 0) so that a missing ω or φ factor would show.
  ReferenceSpec spec;
  spec.sinusoids = {{0.1, 0.7, 2.3, 0.4}, {-0.2, 1.5, 0.6, -1.1}};
  auto ref = CreateOrDie(spec, 2);
  ASSERT_NE(ref, nullptr);
  const double h = 1e-4;
  Eigen::VectorXd q(2), dq(2), ddq(2), qp(2), dqp(2), ddqp(2), qm(2), dqm(2), ddqm(2);
  for (double t : {0.0, 0.8, 3.3}) {
    ASSERT_TRUE(ref->Evaluate(t, q, dq, ddq));
    ASSERT_TRUE(ref->Evaluate(t + h, qp, dqp, ddqp));
    ASSERT_TRUE(ref->Evaluate(t - h, qm, dqm, ddqm));
    for (int i = 0; i < 2; ++i) {
      const Sinusoid& s = spec.sinusoids[static_cast<std::size_t>(i)];
      const double a = std::abs(s.amplitude), w = s.omega;
      // Central difference: truncation |f'''|·h²/6 ≤ A·ω³·h²/6 (A·ω⁴·h²/6 for the second
      // derivative from q̇), plus rounding ≈ ε·|f|/h.
      const double tol_v = a * w * w * w * h * h / 6.0 + 4.0 * kEps * (std::abs(s.offset) + a) / h;
      const double tol_a = a * w * w * w * w * h * h / 6.0 + 4.0 * kEps * a * w / h;
      EXPECT_NEAR(dq[i], (qp[i] - qm[i]) / (2 * h), tol_v) << "joint " << i << ", t = " << t;
      EXPECT_NEAR(ddq[i], (dqp[i] - dqm[i]) / (2 * h), tol_a) << "joint " << i << ", t = " << t;
      // And exactly the analytic formulas.
      const double arg = w * t + s.phase;
      EXPECT_DOUBLE_EQ(q[i], s.offset + s.amplitude * std::sin(arg));
      EXPECT_DOUBLE_EQ(dq[i], s.amplitude * w * std::cos(arg));
      EXPECT_DOUBLE_EQ(ddq[i], -s.amplitude * w * w * std::sin(arg));
    }
  }
}

TEST(ReferenceTest, ExpressionReferenceReturnsTheGivenDerivatives) {
  ReferenceSpec spec;
  spec.kind = ReferenceSpec::Kind::kExpression;
  spec.positions = {"0.2+0.2*cos(t)", "0.25+0.25*sin(t)"};
  spec.velocities = {"-0.2*sin(t)", "0.25*cos(t)"};
  spec.accelerations = {"-0.2*cos(t)", "-0.25*sin(t)"};
  auto ref = CreateOrDie(spec, 2);
  ASSERT_NE(ref, nullptr);
  Eigen::VectorXd q(2), dq(2), ddq(2);
  for (double t : {0.0, 1.3, 7.0}) {
    ASSERT_TRUE(ref->Evaluate(t, q, dq, ddq));
    EXPECT_NEAR(q[0], 0.2 + 0.2 * std::cos(t), 1e-15);
    EXPECT_NEAR(q[1], 0.25 + 0.25 * std::sin(t), 1e-15);
    EXPECT_NEAR(dq[0], -0.2 * std::sin(t), 1e-15);
    EXPECT_NEAR(dq[1], 0.25 * std::cos(t), 1e-15);
    EXPECT_NEAR(ddq[0], -0.2 * std::cos(t), 1e-15);
    EXPECT_NEAR(ddq[1], -0.25 * std::sin(t), 1e-15);
  }
}

TEST(ReferenceTest, ExpressionReferenceRequiresVelocityAndAcceleration) {
  ReferenceSpec spec;
  spec.kind = ReferenceSpec::Kind::kExpression;
  spec.positions = {"t", "2*t", "3*t"};
  EXPECT_EQ(CreateError(spec, 3),
            "reference.velocities: required with reference.positions (3 expressions), got 0");
  spec.velocities = {"1", "2", "3"};
  EXPECT_EQ(CreateError(spec, 3),
            "reference.accelerations: required with reference.positions (3 expressions), got 0");
  spec.accelerations = {"0", "0", "0"};
  EXPECT_EQ(CreateError(spec, 3), "(created)");
}

TEST(ReferenceTest, SizesMustMatchTheJointCount) {
  EXPECT_THAT(CreateError(RobotReference(), 2),
              StartsWith("reference.sinusoids: 3 sinusoids for a 2-joint plant"));
  ReferenceSpec spec;
  spec.kind = ReferenceSpec::Kind::kExpression;
  spec.positions = {"t"};
  spec.velocities = {"1"};
  spec.accelerations = {"0"};
  EXPECT_THAT(CreateError(spec, 2),
              StartsWith("reference.positions: 1 expressions for a 2-joint plant"));
}

TEST(ReferenceTest, NonFiniteSinusoidParameterIsRefusedByName) {
  ReferenceSpec spec = RobotReference();
  spec.sinusoids[1].omega = std::numeric_limits<double>::infinity();
  EXPECT_EQ(CreateError(spec, 3), "reference.sinusoids[1].omega: must be finite, got inf");
  spec = RobotReference();
  spec.sinusoids[2].phase = std::nan("");
  EXPECT_THAT(CreateError(spec, 3), StartsWith("reference.sinusoids[2].phase: must be finite"));
  // Finite parameters whose q̈_d = −A·ω²·sin(·) overflows: refused, not a divergence at t = 0.
  spec = RobotReference();
  spec.sinusoids[0].omega = 1e300;
  EXPECT_EQ(CreateError(spec, 3),
            "reference.sinusoids[0]: q_d = offset + amplitude·sin(omega·t + phase) and its "
            "derivatives up to amplitude·omega² must be finite, got offset 0.5, amplitude 0.5, "
            "omega 1e+300");
}

TEST(ReferenceTest, ExpressionsMayUseOnlyTime) {
  ReferenceSpec spec;
  spec.kind = ReferenceSpec::Kind::kExpression;
  spec.positions = {"t", "q1"};
  spec.velocities = {"1", "0"};
  spec.accelerations = {"0", "0"};
  EXPECT_EQ(CreateError(spec, 2), "reference.positions[1]: unknown variable 'q1' (known: t)");
  spec.positions = {"t", "t"};
  spec.accelerations = {"0", "0*"};
  EXPECT_THAT(CreateError(spec, 2), StartsWith("reference.accelerations[1]: "));
}

TEST(ReferenceTest, NonFiniteValueIsReported) {
  ReferenceSpec spec;
  spec.kind = ReferenceSpec::Kind::kExpression;
  spec.positions = {"1/(t-1)"};
  spec.velocities = {"0"};
  spec.accelerations = {"0"};
  auto ref = CreateOrDie(spec, 1);
  ASSERT_NE(ref, nullptr);
  Eigen::VectorXd q(1), dq(1), ddq(1);
  EXPECT_TRUE(ref->Evaluate(0.0, q, dq, ddq));
  EXPECT_FALSE(ref->Evaluate(1.0, q, dq, ddq));
}

// An expression reference evaluated ahead at the loop's step times (SetStepTimes) against per
// call, bit for bit, over several blocks, off the steps, at −0 and after going back to t = 0; a
// non-finite row is reported as per call. (Sinusoids are evaluated per call either way.)
TEST(ReferenceTest, StepTimesAheadAreThePerCallValuesBitForBit) {
  ReferenceSpec spec;
  spec.kind = ReferenceSpec::Kind::kExpression;
  // A pole at the step time 410·2⁻¹⁵ (exact), under a ternary (run value by value).
  spec.positions = {"0.2+0.2*cos(t)", "t>0.01?1/(t-0.01251220703125):0", "sin(3*t)^2"};
  spec.velocities = {"-0.2*sin(t)", "0", "6*sin(3*t)*cos(3*t)"};
  spec.accelerations = {"-0.2*cos(t)", "0", "18*cos(6*t)"};
  const double dt = 0x1p-15;
  auto ahead = CreateOrDie(spec, 3);
  auto per_call = CreateOrDie(spec, 3);
  ASSERT_NE(ahead, nullptr);
  ASSERT_NE(per_call, nullptr);
  ahead->SetStepTimes(dt);
  Eigen::VectorXd q(3), dq(3), ddq(3), q_ref(3), dq_ref(3), ddq_ref(3);
  const auto bits = [](const Eigen::VectorXd& v) {
    std::vector<std::uint64_t> b;
    for (double x : v) b.push_back(std::bit_cast<std::uint64_t>(x));
    return b;
  };
  const auto compare = [&](double t) {
    const bool finite = ahead->Evaluate(t, q, dq, ddq);
    EXPECT_EQ(finite, per_call->Evaluate(t, q_ref, dq_ref, ddq_ref)) << "t = " << t;
    EXPECT_EQ(bits(q), bits(q_ref)) << "t = " << t;
    EXPECT_EQ(bits(dq), bits(dq_ref)) << "t = " << t;
    EXPECT_EQ(bits(ddq), bits(ddq_ref)) << "t = " << t;
    return finite;
  };
  int not_finite = 0;
  for (int k = 0; k < 1000; ++k) not_finite += !compare(static_cast<double>(k) * dt);
  for (double t : {0.0123, dt / 3, -0.0, 1e-300}) compare(t);
  for (int k = 0; k < 100; ++k) compare(static_cast<double>(k) * dt);
  EXPECT_EQ(not_finite, 1);  // the pole at k = 410
}

}  // namespace
}  // namespace armbench::scenes
