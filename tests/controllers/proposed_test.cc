#include "controllers/proposed.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

namespace armbench::controllers::proposed_test {
namespace {

constexpr double kPi = std::numbers::pi;

// Measured state and reference for an m = 2 arm.
struct Sample {
  double t{0.7};
  Eigen::VectorXd q{{0.3, -0.4}}, dq{{0.9, 1.2}};
  Eigen::VectorXd q_ref{{0.25, -0.3}}, dq_ref{{0.5, 1.0}}, ddq_ref{{0.0, 0.0}};
  ControlInput input() const { return {t, q, dq, q_ref, dq_ref, ddq_ref}; }
};

ProposedParams RobotParams() {
  ProposedParams p;    // Section V-B: k = 100, λ1 = 20, σ1 = 0.1, ν = 0.5e^{−0.5t}, robot φ
  p.theta_hat0 = 2.0;  // non-zero so that the adaptive term of η is exercised
  p.zeta0 = 1.0;
  return p;
}

// The signals compute() writes, unpacked by its declaration: s (into `s`), zeta, theta_hat, hbar.
struct Trace {
  double zeta, theta_hat, hbar;
};
Trace Compute(Controller& c, const ControlInput& in, double h, Eigen::VectorXd& u,
              Eigen::VectorXd& s) {
  const int m = c.dof();
  std::vector<double> states(static_cast<std::size_t>(StatesWidth(c.states(), m)));
  c.compute(in, h, u, states);
  s = Eigen::Map<const Eigen::VectorXd>(states.data(), m);
  return {states[m], states[m + 1], states[m + 2]};
}

std::unique_ptr<Proposed> Make(const ProposedParams& p, int m = 2) {
  auto c = Proposed::Create(p, m);
  EXPECT_TRUE(c.ok()) << c.status();
  return std::move(c).value();
}

// The expected signals, by hand from (fu2)/(fa2)/(core) for the Sample above.
struct Expected {
  double s1, s2, u1, u2, hbar, zeta_next, theta_next;
};
Expected HandComputed(const ProposedParams& p, const Sample& x, double h) {
  const double e1 = x.q(0) - x.q_ref(0), e2 = x.q(1) - x.q_ref(1);
  const double de1 = x.dq(0) - x.dq_ref(0), de2 = x.dq(1) - x.dq_ref(1);
  const double s1 = p.lambda1 * e1 + de1, s2 = p.lambda1 * e2 + de2;
  const double ns = std::sqrt(s1 * s1 + s2 * s2);
  const double nq = std::sqrt(x.q(0) * x.q(0) + x.q(1) * x.q(1));
  const double ndq = std::sqrt(x.dq(0) * x.dq(0) + x.dq(1) * x.dq(1));
  const double nPhi =
      std::sqrt(p.lambda1 * de1 * p.lambda1 * de1 + p.lambda1 * de2 * p.lambda1 * de2);
  const double phi_f = ndq * ndq + ndq * nq + ndq + nq + 1.0;
  const double phi = nPhi + phi_f + 1.0 + 0.5 * ndq * ns;
  const double nu = p.nu.nu0 * std::exp(-p.nu.c * x.t);
  const double hbar =
      std::exp(p.nussbaum.a * p.zeta0 * p.zeta0) * std::cos(p.nussbaum.b * kPi * p.zeta0);
  const double eta1 = p.k * s1 + p.theta_hat0 * phi * phi * s1 / (phi * ns + nu);
  const double eta2 = p.k * s2 + p.theta_hat0 * phi * phi * s2 / (phi * ns + nu);
  return {s1,
          s2,
          hbar * eta1,
          hbar * eta2,
          hbar,
          p.zeta0 + h * p.sigma1 * (s1 * eta1 + s2 * eta2),
          p.theta_hat0 + h * p.sigma2 * phi * phi * ns * ns / (phi * ns + nu)};
}

void ExpectRel(double actual, double expected, const char* what) {
  EXPECT_NEAR(actual, expected, 1e-12 * std::max(1.0, std::abs(expected))) << what;
}

TEST(ProposedTest, DeclaresTheFilteredErrorItsAdaptiveStatesAndTheNussbaumGain) {
  auto c = Make(RobotParams());
  const auto states = c->states();
  ASSERT_EQ(states.size(), 4u);
  const std::pair<std::string_view, StateKind> want[] = {{"s", StateKind::kDerived},
                                                         {"zeta", StateKind::kAdaptive},
                                                         {"theta_hat", StateKind::kAdaptive},
                                                         {"hbar", StateKind::kDerived}};
  for (std::size_t i = 0; i < states.size(); ++i) {
    EXPECT_EQ(states[i].name, want[i].first);
    EXPECT_EQ(states[i].kind, want[i].second) << want[i].first;
    EXPECT_FALSE(states[i].doc.empty());
  }
  EXPECT_EQ(states[0].width, Width::kPerJoint);
  EXPECT_EQ(StatesWidth(states, 2), 5);
}

TEST(ProposedTest, ComputeWritesFu2ControlAndFilteredError) {
  const ProposedParams p = RobotParams();
  auto c = Make(p);
  const Sample x;
  const double h = 1e-3;
  const Expected want = HandComputed(p, x, h);
  Eigen::VectorXd u(2), s(2);
  const Trace tr = Compute(*c, x.input(), h, u, s);
  ExpectRel(s(0), want.s1, "s1");
  ExpectRel(s(1), want.s2, "s2");
  ExpectRel(u(0), want.u1, "u1");
  ExpectRel(u(1), want.u2, "u2");
  // The trace describes the states used for this u: their values at t.
  EXPECT_EQ(tr.zeta, p.zeta0);
  EXPECT_EQ(tr.theta_hat, p.theta_hat0);
  ExpectRel(tr.hbar, want.hbar, "hbar");
}

TEST(ProposedTest, ZetaAndThetaHatAdvanceByOneEulerStepOfFa2) {
  const ProposedParams p = RobotParams();
  auto c = Make(p);
  const Sample x;
  const double h = 1e-3;
  const Expected want = HandComputed(p, x, h);
  Eigen::VectorXd u(2), s(2);
  Compute(*c, x.input(), h, u, s);
  const Trace next = Compute(*c, x.input(), h, u, s);
  ExpectRel(next.zeta, want.zeta_next, "zeta(t+h)");
  ExpectRel(next.theta_hat, want.theta_next, "theta_hat(t+h)");
  EXPECT_GT(next.zeta, p.zeta0);
  EXPECT_GT(next.theta_hat, p.theta_hat0);
}

TEST(ProposedTest, ResetRestoresInitialAdaptiveStates) {
  const ProposedParams p = RobotParams();
  auto c = Make(p);
  const Sample x;
  Eigen::VectorXd u(2), s(2);
  for (int i = 0; i < 5; ++i) Compute(*c, x.input(), 1e-2, u, s);
  c->reset();
  const Trace tr = Compute(*c, x.input(), 1e-2, u, s);
  EXPECT_EQ(tr.zeta, p.zeta0);
  EXPECT_EQ(tr.theta_hat, p.theta_hat0);
  EXPECT_EQ(c->dof(), 2);
}

TEST(ProposedTest, ControlReversesDirectionWhenZetaCrossesFive) {
  // ħ = exp(0.07ζ²)cos(0.1πζ) is > 0 for ζ < 5 and < 0 on (5, 15): u = ħη with η ∥ s.
  const Sample x;
  Eigen::VectorXd u(2), s(2);
  for (double zeta0 : {4.0, 6.0}) {
    ProposedParams p = RobotParams();
    p.zeta0 = zeta0;
    auto c = Make(p);
    Compute(*c, x.input(), 1e-3, u, s);
    const double along = u.dot(s);
    if (zeta0 < 5.0) {
      EXPECT_GT(along, 0.0);
    } else {
      EXPECT_LT(along, 0.0);
    }
  }
}

TEST(ProposedTest, ThetaHatAndZetaNeverDecreaseOverRandomStates) {
  auto c = Make(RobotParams(), 3);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> d(-2.0, 2.0);
  Eigen::VectorXd q(3), dq(3), qr(3), dqr(3), ddqr(3), u(3), s(3);
  double last_theta = -1.0, last_zeta = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < 2000; ++i) {
    for (Eigen::VectorXd* v : {&q, &dq, &qr, &dqr, &ddqr}) {
      for (int j = 0; j < 3; ++j) (*v)(j) = d(rng);
    }
    const double t = 1e-2 * i;
    const Trace tr = Compute(*c, {t, q, dq, qr, dqr, ddqr}, 1e-5, u, s);
    ASSERT_TRUE(std::isfinite(tr.theta_hat));
    EXPECT_GE(tr.theta_hat, last_theta) << i;
    EXPECT_GE(tr.zeta, last_zeta) << i;
    last_theta = tr.theta_hat;
    last_zeta = tr.zeta;
  }
  EXPECT_GT(last_theta, RobotParams().theta_hat0);
}

TEST(ProposedTest, ZeroErrorWithVanishedNuGivesZeroControlNotNaN) {
  // ν(t) = 0.5e^{−0.5t} underflows to 0 at t = 1e4: φ‖s‖ + ν = 0 when s = 0.
  ProposedParams p = RobotParams();
  auto c = Make(p);
  ASSERT_EQ(Nu(p.nu, 1e4), 0.0);
  Sample x;
  x.t = 1e4;
  x.q_ref = x.q;
  x.dq_ref = x.dq;
  Eigen::VectorXd u(2), s(2);
  Compute(*c, x.input(), 1e-3, u, s);
  const Trace tr = Compute(*c, x.input(), 1e-3, u, s);
  EXPECT_TRUE(u.isZero(0.0)) << u.transpose();
  EXPECT_TRUE(s.isZero(0.0));
  EXPECT_EQ(tr.theta_hat, p.theta_hat0);
  EXPECT_EQ(tr.zeta, p.zeta0);
}

// ħ(0) = 1, then ζ > 0 after one step (ζ̇ = σ1·sᵀη > 0) and exp(1e300·ζ²) = Inf: the law
// reports the overflow as a non-finite control (what the loop's divergence watch acts on).
TEST(ProposedTest, OverflowingNussbaumGainYieldsNonFiniteControl) {
  ProposedParams p = RobotParams();
  p.zeta0 = 0.0;
  p.nussbaum.a = 1e300;
  auto c = Make(p);
  const Sample x;
  Eigen::VectorXd u(2), s(2);
  const Trace first = Compute(*c, x.input(), 1e-3, u, s);
  EXPECT_EQ(first.hbar, 1.0);
  EXPECT_TRUE(u.allFinite());
  const Trace second = Compute(*c, x.input(), 1e-3, u, s);
  EXPECT_GT(second.zeta, 0.0);
  EXPECT_FALSE(std::isfinite(second.hbar));
  EXPECT_FALSE(u.allFinite());
}

TEST(ProposedValidateTest, RefusesBadParametersNamingTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    void (*mutate)(ProposedParams&, double, double);
    const char* message;
  };
  const Case cases[] = {
      {[](ProposedParams& p, double, double) { p.k = -1.0; }, "k: must be > 0, got -1"},
      {[](ProposedParams& p, double, double) { p.k = 0.0; }, "k: must be > 0, got 0"},
      {[](ProposedParams& p, double, double i) { p.k = i; }, "k: must be finite, got inf"},
      {[](ProposedParams& p, double, double) { p.lambda1 = -1.0; }, "lambda1: must be > 0, got -1"},
      {[](ProposedParams& p, double, double) { p.sigma1 = -1.0; }, "sigma1: must be > 0, got -1"},
      {[](ProposedParams& p, double n, double) { p.sigma2 = n; }, "sigma2: must be finite, got nan"},
      {[](ProposedParams& p, double n, double) { p.zeta0 = n; }, "zeta0: must be finite, got nan"},
      {[](ProposedParams& p, double, double) { p.zeta0 = -3.0; }, "zeta0: must be >= 0, got -3"},
      {[](ProposedParams& p, double, double) { p.theta_hat0 = -1.0; },
       "theta_hat0: must be >= 0, got -1"},
      {[](ProposedParams& p, double, double) { p.nussbaum.a = -1.0; },
       "nussbaum.a: must be > 0, got -1"},
      {[](ProposedParams& p, double, double) { p.nussbaum.b = -1.0; },
       "nussbaum.b: must be > 0, got -1"},
      {[](ProposedParams& p, double, double) { p.nu.nu0 = -1.0; }, "nu.nu0: must be > 0, got -1"},
      {[](ProposedParams& p, double, double) { p.nu.c = -1.0; }, "nu.c: must be > 0, got -1"},
      // A gain that overflows at ζ(0) already: exp(0.07·200²) = Inf.
      {[](ProposedParams& p, double, double) { p.zeta0 = 200.0; },
       "zeta0: the Nussbaum gain hbar(zeta0) = inf is not finite at zeta0 = 200 (nussbaum "
       "exp_sq_cos, a = 0.07, b = 0.1)"},
  };
  EXPECT_TRUE(Validate(ProposedParams{}).ok());
  for (const Case& c : cases) {
    ProposedParams p;
    c.mutate(p, nan, inf);
    const absl::Status st = Validate(p);
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << c.message;
    EXPECT_EQ(st.message(), c.message);
    auto created = Proposed::Create(p, 2);
    ASSERT_FALSE(created.ok());
    EXPECT_EQ(created.status(), st);
  }
}

TEST(ProposedValidateTest, AcceptsZeroThetaHat0AndRefusesZeroJoints) {
  ProposedParams p;
  p.theta_hat0 = 0.0;  // (fa2): θ̂(0) ≥ 0
  EXPECT_TRUE(Proposed::Create(p, 1).ok());
  auto bad = Proposed::Create(p, 0);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(), "m: must be >= 1, got 0");
}

// The numerical example (afs1) of Section IV-B with the paper's design parameters, for both
// control directions b = ±1: the same controller must track. For b = +1 (αgρ + ρgᵀα > 0) the
// stabilising gain is ħ < 0, which ζ reaches by crossing 5; for b = −1 ħ(ζ) stays > 0.
void RunPaperMimoExample(double b, double* late_max_error, Trace* last) {
  ProposedParams p;
  p.k = 100.0;
  p.sigma1 = 1.0;
  p.sigma2 = 0.1;
  p.lambda1 = 10.0;
  p.zeta0 = 1.0;
  p.theta_hat0 = 0.0;
  p.nu = {NuKind::kExp, 0.5, 0.5};
  p.core = {CoreFunctionKind::kMimo, true};
  auto c = Make(p);
  Eigen::VectorXd x1{{0.2, 0.1}}, x2{{0.0, 0.0}}, qd(2), dqd(2), ddqd(2), u(2), s(2);
  const double h = 1e-4, t_end = 20.0;
  double last_zeta = p.zeta0;
  *late_max_error = 0.0;
  for (int i = 0; i * h < t_end; ++i) {
    const double t = i * h;
    qd << 0.2 + 0.2 * std::cos(t), 0.25 + 0.25 * std::sin(t);
    dqd << -0.2 * std::sin(t), 0.25 * std::cos(t);
    ddqd << -0.2 * std::cos(t), -0.25 * std::sin(t);
    *last = Compute(*c, {t, x1, x2, qd, dqd, ddqd}, h, u, s);
    ASSERT_GE(last->zeta, last_zeta);  // ζ̇ = σ1·sᵀη ≥ 0
    last_zeta = last->zeta;
    const Eigen::Vector2d f(0.5 * x2(0) * std::sin(x1(0)), 0.6 * x2(1) * std::tanh(x2(0)));
    Eigen::Matrix2d g;
    g << 2 + 0.1 * std::cos(t), 2 + 0.1 * std::cos(x1(0) * x2(0)),
        2 + 0.1 * std::sin(x1(1) * x2(1)), 3 + 0.1 * std::sin(t);
    const Eigen::Vector2d d(0.05 * x1(0) * x2(0) * std::sin(t), 0.05 * x1(1) * x2(1) * std::sin(t));
    const Eigen::Vector2d rho =
        t <= 3.0 ? Eigen::Vector2d(0.9 + 0.1 * std::sin(t), 1 - 0.2 * std::tanh(t))
                 : Eigen::Vector2d(0.8 + 0.2 * std::sin(t), 0.2);
    const Eigen::Vector2d eps(0.02 * std::tanh(2 * t), 0.02 * std::cos(3 * t));
    const Eigen::Vector2d u_a = b * rho.cwiseProduct(u) + eps;  // (af), polarity b on ρ·u
    const Eigen::Vector2d acc = f + g * u_a + d;                // (afs1)
    x2 += h * acc;                                          // semi-implicit Euler
    x1 += h * x2;
    if (t > 15.0) *late_max_error = std::max(*late_max_error, (x1 - qd).cwiseAbs().maxCoeff());
  }
}

TEST(ProposedClosedLoopTest, TracksPaperMimoExampleInBothControlDirections) {
  // Initial error ‖e(0)‖ = 0.25; "tracks" = every |e_i| < 5e-3 (2% of the amplitude) on [15, 20].
  double err_pos = 0.0, err_neg = 0.0;
  Trace pos, neg;
  RunPaperMimoExample(+1.0, &err_pos, &pos);
  RunPaperMimoExample(-1.0, &err_neg, &neg);
  EXPECT_LT(err_pos, 5e-3);
  EXPECT_LT(err_neg, 5e-3);
  EXPECT_LT(pos.hbar, 0.0);
  EXPECT_GT(pos.zeta, 5.0);
  EXPECT_GT(neg.hbar, 0.0);
  EXPECT_LT(neg.zeta, 5.0);
  EXPECT_TRUE(std::isfinite(pos.theta_hat));
  EXPECT_TRUE(std::isfinite(neg.theta_hat));
}

}  // namespace
}  // namespace armbench::controllers::proposed_test
