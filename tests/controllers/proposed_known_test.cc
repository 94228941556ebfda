#include "controllers/proposed_known.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace armbench::controllers::proposed_known_test {
namespace {

struct Sample {
  double t{1.3};
  Eigen::VectorXd q{{0.5, 0.1, 0.12}}, dq{{0.2, -0.1, 0.3}};
  Eigen::VectorXd q_ref{{0.45, 0.15, 0.1}}, dq_ref{{0.1, 0.0, 0.25}}, ddq_ref{{0.0, 0.0, 0.0}};
  ControlInput input() const { return {t, q, dq, q_ref, dq_ref, ddq_ref}; }
};

// The signals compute() writes, unpacked by its declaration: s (into `s`), then theta_hat.
struct Trace {
  double theta_hat;
};
Trace Compute(Controller& c, const ControlInput& in, double h, Eigen::VectorXd& u,
              Eigen::VectorXd& s) {
  const int m = c.dof();
  std::vector<double> states(static_cast<std::size_t>(StatesWidth(c.states(), m)));
  c.compute(in, h, u, states);
  s = Eigen::Map<const Eigen::VectorXd>(states.data(), m);
  return {states[m]};
}

std::unique_ptr<ProposedKnown> Make(const ProposedKnownParams& p, int m = 3) {
  auto c = ProposedKnown::Create(p, m);
  EXPECT_TRUE(c.ok()) << c.status();
  return std::move(c).value();
}

double Norm3(double a, double b, double c) { return std::sqrt(a * a + b * b + c * c); }

// By hand from (ru2) and the robot core function of Section V-B, for a 3-joint Sample.
struct Expected {
  double s[3], u[3], theta_next;
};
Expected HandComputed(const ProposedKnownParams& p, const Sample& x, double h) {
  Expected out{};
  double e[3], de[3];
  for (int i = 0; i < 3; ++i) {
    e[i] = x.q(i) - x.q_ref(i);
    de[i] = x.dq(i) - x.dq_ref(i);
    out.s[i] = p.lambda1 * e[i] + de[i];
  }
  const double ns = Norm3(out.s[0], out.s[1], out.s[2]);
  const double nq = Norm3(x.q(0), x.q(1), x.q(2));
  const double ndq = Norm3(x.dq(0), x.dq(1), x.dq(2));
  const double nPhi = p.lambda1 * Norm3(de[0], de[1], de[2]);
  double phi = nPhi + (ndq * ndq + ndq * nq + ndq + nq + 1.0) + 1.0;
  if (p.core.include_s_term) phi += 0.5 * ndq * ns;
  const double nu = p.nu.kind == NuKind::kConstant ? p.nu.nu0 : p.nu.nu0 * std::exp(-p.nu.c * x.t);
  for (int i = 0; i < 3; ++i) {
    out.u[i] = -p.k * out.s[i] - p.theta_hat0 * phi * phi * out.s[i] / (phi * ns + nu);
  }
  out.theta_next = p.theta_hat0 + h * p.sigma2 * phi * phi * ns * ns / (phi * ns + nu);
  return out;
}

void ExpectMatches(const ProposedKnownParams& p) {
  auto c = Make(p);
  const Sample x;
  const double h = 2e-3;
  const Expected want = HandComputed(p, x, h);
  Eigen::VectorXd u(3), s(3);
  const Trace tr = Compute(*c, x.input(), h, u, s);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s(i), want.s[i], 1e-12 * std::max(1.0, std::abs(want.s[i]))) << i;
    EXPECT_NEAR(u(i), want.u[i], 1e-12 * std::max(1.0, std::abs(want.u[i]))) << i;
  }
  EXPECT_EQ(tr.theta_hat, p.theta_hat0);
  ASSERT_EQ(c->states().size(), 2u);  // s and θ̂; no Nussbaum argument or gain
  EXPECT_EQ(c->states()[0].name, "s");
  EXPECT_EQ(c->states()[1].name, "theta_hat");
  EXPECT_EQ(c->states()[1].kind, StateKind::kAdaptive);
  const Trace next = Compute(*c, x.input(), h, u, s);
  EXPECT_NEAR(next.theta_hat, want.theta_next, 1e-12 * want.theta_next);
  EXPECT_GT(next.theta_hat, p.theta_hat0);
}

TEST(ProposedKnownTest, ComputeMatchesRu2AndThetaHatEulerStep) {
  ProposedKnownParams p;
  p.theta_hat0 = 1.5;
  ExpectMatches(p);
}

TEST(ProposedKnownTest, SongHuangComputeMatchesRu2WithConstantNuAndNoSTerm) {
  ProposedKnownParams p = SongHuangDefaults();
  p.theta_hat0 = 1.5;
  ExpectMatches(p);
}

TEST(ProposedKnownTest, SongHuangDefaultsAreConstantNuHalfAndNoSTerm) {
  const ProposedKnownParams sh = SongHuangDefaults();
  const ProposedKnownParams base;
  EXPECT_EQ(sh.nu.kind, NuKind::kConstant);
  EXPECT_EQ(sh.nu.nu0, 0.5);
  EXPECT_FALSE(sh.core.include_s_term);
  EXPECT_EQ(sh.core.kind, base.core.kind);
  EXPECT_EQ(sh.k, base.k);
  EXPECT_EQ(sh.lambda1, base.lambda1);
  EXPECT_EQ(sh.sigma2, base.sigma2);
  EXPECT_EQ(sh.theta_hat0, base.theta_hat0);
  EXPECT_TRUE(Validate(sh).ok());
}

TEST(ProposedKnownTest, ControlOpposesFilteredError) {
  auto c = Make(ProposedKnownParams{});
  const Sample x;
  Eigen::VectorXd u(3), s(3);
  Compute(*c, x.input(), 1e-3, u, s);
  EXPECT_LT(u.dot(s), 0.0);
  // With θ̂ = 0 the law is exactly −k·s.
  EXPECT_TRUE(u.isApprox(-100.0 * s, 1e-14));
}

TEST(ProposedKnownTest, ThetaHatNeverDecreasesOverRandomStates) {
  auto c = Make(ProposedKnownParams{}, 2);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-3.0, 3.0);
  Eigen::VectorXd q(2), dq(2), qr(2), dqr(2), ddqr(2), u(2), s(2);
  double last = -1.0;
  for (int i = 0; i < 2000; ++i) {
    for (Eigen::VectorXd* v : {&q, &dq, &qr, &dqr, &ddqr}) {
      for (int j = 0; j < 2; ++j) (*v)(j) = d(rng);
    }
    const Trace tr = Compute(*c, {1e-2 * i, q, dq, qr, dqr, ddqr}, 1e-5, u, s);
    EXPECT_GE(tr.theta_hat, last) << i;
    last = tr.theta_hat;
  }
  EXPECT_GT(last, 0.0);
}

TEST(ProposedKnownTest, ZeroErrorWithVanishedNuGivesZeroControlNotNaN) {
  ProposedKnownParams p;
  p.theta_hat0 = 3.0;
  auto c = Make(p);
  Sample x;
  x.t = 1e4;  // ν = 0.5e^{−5000} = 0
  x.q_ref = x.q;
  x.dq_ref = x.dq;
  Eigen::VectorXd u(3), s(3);
  Compute(*c, x.input(), 1e-3, u, s);
  const Trace tr = Compute(*c, x.input(), 1e-3, u, s);
  EXPECT_TRUE(u.isZero(0.0)) << u.transpose();
  EXPECT_EQ(tr.theta_hat, 3.0);
}

TEST(ProposedKnownTest, ResetRestoresThetaHat0) {
  ProposedKnownParams p;
  p.theta_hat0 = 0.25;
  auto c = Make(p);
  const Sample x;
  Eigen::VectorXd u(3), s(3);
  for (int i = 0; i < 3; ++i) Compute(*c, x.input(), 1e-2, u, s);
  c->reset();
  EXPECT_EQ(Compute(*c, x.input(), 1e-2, u, s).theta_hat, 0.25);
  EXPECT_EQ(c->dof(), 3);
}

TEST(ProposedKnownValidateTest, RefusesBadParametersNamingTheField) {
  EXPECT_TRUE(Validate(ProposedKnownParams{}).ok());
  struct Case {
    void (*mutate)(ProposedKnownParams&);
    const char* message;
  };
  const Case cases[] = {
      {[](ProposedKnownParams& p) { p.k = -1.0; }, "k: must be > 0, got -1"},
      {[](ProposedKnownParams& p) { p.lambda1 = 0.0; }, "lambda1: must be > 0, got 0"},
      {[](ProposedKnownParams& p) { p.sigma2 = -1.0; }, "sigma2: must be > 0, got -1"},
      {[](ProposedKnownParams& p) { p.theta_hat0 = -1.0; }, "theta_hat0: must be >= 0, got -1"},
      {[](ProposedKnownParams& p) { p.theta_hat0 = std::numeric_limits<double>::infinity(); },
       "theta_hat0: must be finite, got inf"},
      {[](ProposedKnownParams& p) { p.nu.nu0 = -1.0; }, "nu.nu0: must be > 0, got -1"},
      {[](ProposedKnownParams& p) { p.nu.c = std::numeric_limits<double>::quiet_NaN(); },
       "nu.c: must be finite, got nan"},
  };
  for (const Case& c : cases) {
    ProposedKnownParams p;
    c.mutate(p);
    const absl::Status st = Validate(p);
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << c.message;
    EXPECT_EQ(st.message(), c.message);
    auto created = ProposedKnown::Create(p, 3);
    ASSERT_FALSE(created.ok());
    EXPECT_EQ(created.status(), st);
  }
  auto bad = ProposedKnown::Create(ProposedKnownParams{}, 0);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(), "m: must be >= 1, got 0");
}

// Remark 12: with a known direction (here M⁻¹-like g > 0 with a 20% effectiveness fault after
// t = 2) the simplified law (ru2) tracks a 2-joint double integrator ẍ = g·ρ·u + d.
TEST(ProposedKnownClosedLoopTest, TracksFaultyDoubleIntegratorWithKnownDirection) {
  for (const ProposedKnownParams& p : {ProposedKnownParams{}, SongHuangDefaults()}) {
    auto c = Make(p, 2);
    Eigen::VectorXd x1{{0.5, -0.2}}, x2{{0.0, 0.0}}, qd(2), dqd(2), ddqd(2), u(2), s(2);
    const double h = 1e-4;
    double late = 0.0;
    for (int i = 0; i * h < 10.0; ++i) {
      const double t = i * h;
      qd << std::sin(t), 0.5 * std::cos(t);
      dqd << std::cos(t), -0.5 * std::sin(t);
      ddqd << -std::sin(t), -0.5 * std::cos(t);
      Compute(*c, {t, x1, x2, qd, dqd, ddqd}, h, u, s);
      Eigen::Matrix2d g;
      g << 1.0, 0.2, 0.2, 0.8;
      const Eigen::Vector2d rho = t < 2.0 ? Eigen::Vector2d(1.0, 1.0) : Eigen::Vector2d(0.8, 0.2);
      const Eigen::Vector2d d(0.3 * std::sin(x1(0)) * x2(1), 0.1 * std::cos(t));
      x2 += h * (g * rho.cwiseProduct(u) + d);
      x1 += h * x2;
      if (t > 8.0) late = std::max(late, (x1 - qd).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(late, 5e-3) << (p.nu.kind == NuKind::kConstant ? "song_huang" : "proposed_known");
  }
}

}  // namespace
}  // namespace armbench::controllers::proposed_known_test
