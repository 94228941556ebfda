// Assumption 4 along a run: the monitor against closed forms (2×2 eigenvalues by hand, α = M
// giving 2bρ exactly), its input checks, and the pre-run check of ρ against 0 < ρ ≤ 1.
#include "sim/controllability.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <optional>

#include "scenarios/presets.h"
#include "scenes/bullet_arm.h"
#include "scenes/fault_model.h"
#include "scenes/mimo_plant.h"
#include "sim/simulation.h"

namespace armbench::sim {
namespace {

using scenarios::AlphaKind;

// Extreme eigenvalues of a symmetric 2×2 [a b; b d] in closed form.
std::pair<double, double> Eigen2(double a, double b, double d) {
  const double mean = 0.5 * (a + d), radius = std::hypot(0.5 * (a - d), b);
  return {mean - radius, mean + radius};
}

std::unique_ptr<ControllabilityMonitor> Monitor(scenarios::ControllabilitySpec spec, int m,
                                                double polarity, bool mass) {
  auto monitor = ControllabilityMonitor::Create(spec, m, polarity, mass);
  EXPECT_TRUE(monitor.ok()) << monitor.status();
  return monitor.ok() ? *std::move(monitor) : nullptr;
}

TEST(Controllability, IdentityOnTheMimoExampleIsTheTraditionalConditionByHand) {
  scenes::PaperMimo2Plant plant;
  const Eigen::Vector2d x1(0.3, -0.2), x2(0.5, 0.7);
  plant.Reset(x1, x2);
  const double t = 2.5 * M_PI;  // ρ1 = 0.8 + 0.2 sin t = 1 after the jump, ρ2 = 0.2
  const Eigen::VectorXd rho = Eigen::Vector2d(0.8 + 0.2 * std::sin(t), 0.2);
  for (double b : {1.0, -1.0}) {
    auto monitor = Monitor({AlphaKind::kIdentity, {}}, 2, b, false);
    ASSERT_TRUE(monitor->Update(t, x1, x2, plant, rho));
    // g of (afs1); A = b(gρ + ρgᵀ).
    const double g11 = 2 + 0.1 * std::cos(t), g12 = 2 + 0.1 * std::cos(x1[0] * x2[0]);
    const double g21 = 2 + 0.1 * std::sin(x1[1] * x2[1]), g22 = 3 + 0.1 * std::sin(t);
    const auto [lo, hi] =
        Eigen2(b * 2 * g11 * rho[0], b * (g12 * rho[1] + g21 * rho[0]), b * 2 * g22 * rho[1]);
    EXPECT_NEAR(monitor->lambda_min(), lo, 1e-12);
    EXPECT_NEAR(monitor->lambda_max(), hi, 1e-12);
    // After the jump (ρ2 = 0.2) gρ + ρgᵀ is indefinite: the traditional condition fails.
    EXPECT_LT(lo * hi, 0);
    EXPECT_LT(monitor->margin(), 0);
  }
}

TEST(Controllability, TheMimoExamplesAlphaMakesTheSameStateDefinite) {
  scenes::PaperMimo2Plant plant;
  const Eigen::Vector2d x1(0.3, -0.2), x2(0.5, 0.7);
  plant.Reset(x1, x2);
  const double t = 4.0;
  const Eigen::VectorXd rho = Eigen::Vector2d(0.8 + 0.2 * std::sin(t), 0.2);
  auto preset = scenarios::FindPreset("paper-mimo2");
  ASSERT_TRUE(preset.ok());
  auto monitor = Monitor(preset->options.controllability, 2, 1.0, false);
  ASSERT_TRUE(monitor->Update(t, x1, x2, plant, rho));
  // (exa2) at x11 = 0.3, t = 4, by hand: B = αgρ, A = B + Bᵀ.
  Eigen::Matrix2d alpha, g;
  alpha << 1 + 0.1 * std::sin(t), 0.1 * std::sin(0.3), 0.1 * std::sin(0.3), 0.4 + 0.1 * std::cos(t);
  g << 2 + 0.1 * std::cos(t), 2 + 0.1 * std::cos(0.3 * 0.5), 2 + 0.1 * std::sin(-0.2 * 0.7),
      3 + 0.1 * std::sin(t);
  const Eigen::Matrix2d bm = alpha * g * rho.asDiagonal();
  const auto [lo, hi] = Eigen2(2 * bm(0, 0), bm(0, 1) + bm(1, 0), 2 * bm(1, 1));
  EXPECT_NEAR(monitor->lambda_min(), lo, 1e-12);
  EXPECT_NEAR(monitor->lambda_max(), hi, 1e-12);
  EXPECT_GT(lo, 0);
}

// α = M makes αM⁻¹ρ + ρM⁻¹α = 2ρ: the eigenvalues are 2b·min ρ and 2b·max ρ, whatever q is.
TEST(Controllability, InertiaAlphaOnAnArmGivesTwiceRho) {
  auto preset = scenarios::FindPreset("paper-arm3");
  ASSERT_TRUE(preset.ok());
  auto arm = scenes::BulletArm::Create(preset->scene.arm);
  ASSERT_TRUE(arm.ok());
  const Eigen::Vector3d q(0.4, -1.1, 2.0), dq(0.3, 0.1, -0.2);
  (*arm)->Reset(q, dq);
  const Eigen::VectorXd rho = Eigen::Vector3d(0.8, 0.2, 0.25);
  for (double b : {1.0, -1.0}) {
    auto monitor = Monitor({AlphaKind::kInertia, {}}, 3, b, true);
    ASSERT_TRUE(monitor->Update(1.0, q, dq, **arm, rho));
    EXPECT_NEAR(monitor->lambda_min(), b > 0 ? 0.4 : -1.6, 1e-9);
    EXPECT_NEAR(monitor->lambda_max(), b > 0 ? 1.6 : -0.4, 1e-9);
    EXPECT_NEAR(monitor->margin(), 0.4, 1e-9);  // definite in either direction
  }
}

// α = ρ on an arm: ρ(M⁻¹ + M⁻ᵀ)ρ = 2ρM⁻¹ρ, positive definite for any ρ > 0 (Remark 13 ii).
TEST(Controllability, RhoAlphaOnAnArmIsTwiceRhoGRho) {
  auto preset = scenarios::FindPreset("paper-arm3");
  ASSERT_TRUE(preset.ok());
  auto arm = scenes::BulletArm::Create(preset->scene.arm);
  ASSERT_TRUE(arm.ok());
  const Eigen::Vector3d q(0.4, -1.1, 2.0), dq = Eigen::Vector3d::Zero();
  (*arm)->Reset(q, dq);
  const Eigen::VectorXd rho = Eigen::Vector3d(0.8, 0.2, 0.25);
  auto monitor = Monitor({AlphaKind::kRho, {}}, 3, 1.0, true);
  ASSERT_TRUE(monitor->Update(0.0, q, dq, **arm, rho));
  const Eigen::Matrix3d expected =
      2 * rho.asDiagonal() * (*arm)->MassMatrix().inverse() * rho.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(expected);
  EXPECT_NEAR(monitor->lambda_min(), solver.eigenvalues()[0], 1e-9);
  EXPECT_NEAR(monitor->lambda_max(), solver.eigenvalues()[2], 1e-9);
  EXPECT_GT(monitor->lambda_min(), 0);
}

// The closed-form eigenvalues of the 2- and 3-joint sizes (the check at every tick) against the
// general QR iteration, over states across the arm's workspace and faults from mild to severe.
TEST(Controllability, TheClosedFormEigenvaluesAreTheIterationsOnTheArm) {
  auto preset = scenarios::FindPreset("paper-arm3");
  ASSERT_TRUE(preset.ok());
  auto arm = scenes::BulletArm::Create(preset->scene.arm);
  ASSERT_TRUE(arm.ok());
  auto monitor = Monitor({AlphaKind::kIdentity, {}}, 3, 1.0, true);
  std::uint64_t seed = 20261225;
  const auto uniform = [&seed](double lo, double hi) {  // a fixed LCG: the same states everywhere
    seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
    return lo + (hi - lo) * static_cast<double>(seed >> 11) * 0x1.0p-53;
  };
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d q(uniform(-3, 3), uniform(-3, 3), uniform(-3, 3));
    (*arm)->Reset(q, Eigen::Vector3d::Zero());
    const Eigen::VectorXd rho =
        Eigen::Vector3d(uniform(0.01, 1), uniform(0.01, 1), uniform(0.01, 1));
    ASSERT_TRUE(monitor->Update(0.0, q, Eigen::Vector3d::Zero(), **arm, rho));
    const Eigen::Matrix3d g = monitor->gain();  // the tick's own g: the eigenvalues alone compared
    const Eigen::Matrix3d a = g * rho.asDiagonal() + rho.asDiagonal() * g.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> iteration(Eigen::MatrixXd(a),
                                                             Eigen::EigenvaluesOnly);
    const double scale = a.norm();
    EXPECT_NEAR(monitor->lambda_min(), iteration.eigenvalues()[0], 1e-12 * scale) << k;
    EXPECT_NEAR(monitor->lambda_max(), iteration.eigenvalues()[2], 1e-12 * scale) << k;
  }
}

TEST(Controllability, TheMetricsSummariseTheTicks) {
  scenes::PaperMimo2Plant plant;
  const Eigen::Vector2d x1(0.3, -0.2), x2(0.5, 0.7);
  plant.Reset(x1, x2);
  auto monitor = Monitor({AlphaKind::kIdentity, {}}, 2, 1.0, false);
  // Healthy at t = 0, 1 (definite), then ρ2 = 0.2 at t = 2, 3 (indefinite).
  for (double t : {0.0, 1.0, 2.0, 3.0}) {
    const Eigen::VectorXd rho = t < 2 ? Eigen::Vector2d(1.0, 1.0) : Eigen::Vector2d(1.0, 0.2);
    ASSERT_TRUE(monitor->Update(t, x1, x2, plant, rho));
  }
  const ControllabilityResult r = monitor->Finish();
  EXPECT_EQ(r.direction, 1);
  ASSERT_TRUE(r.fail_fraction && r.first_violation_time && r.last_violation_time && r.min_margin);
  EXPECT_DOUBLE_EQ(*r.fail_fraction, 0.5);
  EXPECT_DOUBLE_EQ(*r.first_violation_time, 2.0);
  EXPECT_DOUBLE_EQ(*r.last_violation_time, 3.0);
  EXPECT_LT(*r.min_margin, 0);
  EXPECT_FALSE(r.alpha_min_eigenvalue.has_value());  // only for a given matrix
}

TEST(Controllability, AGivenMatrixMustBeSymmetricAndComplete) {
  const auto status = [](std::vector<std::string> entries) {
    return ControllabilityMonitor::Create({AlphaKind::kMatrix, std::move(entries)}, 2, 1.0, false)
        .status();
  };
  EXPECT_EQ(status({"1", "0.1*sin(q1)", "0.2*sin(q1)", "1"}).message(),
            "options.controllability.alpha_entries[2]: must equal alpha_entries[1] (α is "
            "symmetric: entry (2,1) mirrors (1,2)), got '0.2*sin(q1)' and '0.1*sin(q1)'");
  EXPECT_EQ(status({"1", "0", "1"}).message(),
            "options.controllability.alpha_entries: must have m·m = 4 expressions (α row by "
            "row) for alpha = matrix, got 3");
  EXPECT_NE(status({"1", "0", "0", "x"}).message().find("alpha_entries[3]"), std::string::npos);
  EXPECT_TRUE(status({"1", "0.1 * sin(q1)", "0.1*sin(q1)", "1"}).ok());  // spaces do not matter
  EXPECT_EQ(ControllabilityMonitor::Create({AlphaKind::kInertia, {}}, 2, 1.0, false)
                .status()
                .message(),
            "options.controllability.alpha: inertia (α = M(q), Remark 13 iii) needs an arm "
            "scene; this scene has no mass matrix");
}

TEST(Controllability, AGivenMatrixIsCheckedPositiveDefiniteAlongTheRun) {
  scenes::PaperMimo2Plant plant;
  const Eigen::Vector2d x1(0, 0), x2(0, 0);
  plant.Reset(x1, x2);
  // α = diag(1, cos t): positive definite until t = π/2.
  auto monitor = Monitor({AlphaKind::kMatrix, {"1", "0", "0", "cos(t)"}}, 2, 1.0, false);
  const Eigen::VectorXd rho = Eigen::Vector2d(1, 1);
  for (double t : {0.0, 1.0, 2.0, 3.0}) ASSERT_TRUE(monitor->Update(t, x1, x2, plant, rho));
  const ControllabilityResult r = monitor->Finish();
  ASSERT_TRUE(r.alpha_min_eigenvalue && r.alpha_first_not_positive_time);
  EXPECT_NEAR(*r.alpha_min_eigenvalue, std::cos(3.0), 1e-12);
  EXPECT_DOUBLE_EQ(*r.alpha_first_not_positive_time, 2.0);
}

TEST(Controllability, ThePreRunCheckFindsRhoOutsideThePloeModel) {
  scenes::FaultScenarioSpec spec;
  spec.actuators.resize(3);
  spec.actuators[1].segments = {{0, 2, "1", "0"}, {2, scenes::kForever, "-0.5", "0"}};
  spec.actuators[2].segments = {{0, scenes::kForever, "1+0.5*sin(t)", "0"}};
  auto faults = scenes::FaultModel::Create(spec, 3);
  ASSERT_TRUE(faults.ok());
  const std::vector<RhoViolation> found =
      *CheckRhoProfiles(**faults, 3, 0.01, 400, Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(3));
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].actuator, 1);
  EXPECT_TRUE(found[0].non_positive);
  EXPECT_DOUBLE_EQ(found[0].first_time, 2.0);
  EXPECT_NEAR(found[0].last_time, 3.99, 1e-12);
  EXPECT_DOUBLE_EQ(found[0].worst, -0.5);
  EXPECT_EQ(found[1].actuator, 2);
  EXPECT_FALSE(found[1].non_positive);
  EXPECT_NEAR(found[1].first_time, 0.01, 1e-12);  // 1 + 0.5 sin(0) = 1 is inside
  EXPECT_NEAR(found[1].worst, 1.5, 1e-4);
  EXPECT_NE(RhoWarning(found[0]).find("faults.actuators[1]: rho2 <= 0"), std::string::npos)
      << RhoWarning(found[0]);
}

// What the pre-run check must find, tick by tick: ρ_i(k·h) through FaultModel::Rho at every
// control tick (the check's definition; too costly as its implementation, at a cost that grows
// with the run's steps).
std::vector<RhoViolation> RhoViolationsTickByTick(scenes::FaultModel& faults, int m, double h,
                                                  std::int64_t ticks, const Eigen::VectorXd& q0,
                                                  const Eigen::VectorXd& dq0) {
  std::vector<std::optional<RhoViolation>> found(2 * static_cast<std::size_t>(m));
  Eigen::VectorXd rho(m);
  for (std::int64_t k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * h;
    faults.Rho(t, q0, dq0, rho);
    for (int i = 0; i < m; ++i) {
      const double r = rho[i];
      if (!(r <= 0 || r > 1)) continue;
      auto& v = found[2 * static_cast<std::size_t>(i) + (r <= 0 ? 0 : 1)];
      if (!v) v = RhoViolation{i, t, t, r, r <= 0};
      v->last_time = t;
      v->worst = r <= 0 ? std::min(v->worst, r) : std::max(v->worst, r);
    }
  }
  std::vector<RhoViolation> out;
  for (const auto& v : found) {
    if (v) out.push_back(*v);
  }
  return out;
}

// Constant pieces (one evaluation each, also one that reads the state only), pieces that read t,
// gaps, boundaries on and between ticks, a piece past the run's end, listed out of order: the
// check finds exactly what sampling every tick finds.
TEST(Controllability, ThePreRunCheckFindsWhatEveryTickFinds) {
  scenes::FaultScenarioSpec spec;
  spec.actuators.resize(3);
  spec.actuators[0].segments = {{2.5, 3.0, "-0.25", "0"},
                                {0.1, 0.7, "1.5", "0"},
                                {0.7, 1.2, "0.5+0.7*sin(3*t)", "0"},
                                {1.2345, 2.0, "2*q1+0.5", "0"},  // q1 = 0.5 at q0: ρ = 1.5
                                {3.9951, scenes::kForever, "-2", "0"}};
  spec.actuators[1].segments = {{0, 1, "0.5", "0"}, {1, 3, "1.25-0.5*t", "0"}};
  spec.actuators[2].segments = {{1e-3, 1e300, "1.0000001", "0"}};
  const Eigen::VectorXd q0 = Eigen::Vector3d(0.5, 0, 0), dq0 = Eigen::Vector3d::Zero();
  for (double h : {0.01, 1e-3, 0.003}) {
    for (std::int64_t ticks : {std::int64_t{1}, std::int64_t{250}, std::int64_t{400}, std::int64_t{4000}}) {
      auto a = scenes::FaultModel::Create(spec, 3);
      auto b = scenes::FaultModel::Create(spec, 3);
      ASSERT_TRUE(a.ok() && b.ok());
      const std::vector<RhoViolation> expected = RhoViolationsTickByTick(**a, 3, h, ticks, q0, dq0);
      const std::vector<RhoViolation> found = *CheckRhoProfiles(**b, 3, h, ticks, q0, dq0);
      ASSERT_EQ(found.size(), expected.size()) << "h " << h << " ticks " << ticks;
      for (std::size_t j = 0; j < found.size(); ++j) {
        SCOPED_TRACE(::testing::Message() << "h " << h << " ticks " << ticks << " #" << j);
        EXPECT_EQ(found[j].actuator, expected[j].actuator);
        EXPECT_EQ(found[j].non_positive, expected[j].non_positive);
        EXPECT_EQ(found[j].first_time, expected[j].first_time);
        EXPECT_EQ(found[j].last_time, expected[j].last_time);
        EXPECT_EQ(found[j].worst, expected[j].worst);
      }
    }
  }
}

// The memo of block summaries: over a run of many blocks, with the fault time moved from one
// check to the next (the memo filled by the earlier ones: whole blocks from it, partial ones
// evaluated) and with the memo emptied, the check finds exactly what every tick finds; profiles
// of the state are kept apart by the held state.
TEST(Controllability, ThePreRunCheckWithItsMemoFindsWhatEveryTickFinds) {
  ClearRhoCheckMemo();
  const double h = 1e-4;
  const std::int64_t ticks = 60'000;  // ~15 blocks
  const Eigen::VectorXd dq0 = Eigen::Vector2d::Zero();
  int checks = 0;
  for (double q1 : {0.5, -3.0}) {
    const Eigen::VectorXd q0 = Eigen::Vector2d(q1, 0);
    for (double jump : {2.0, 2.5, 0.40961, 5.99999, 2.5, 3.3}) {
      if (checks % 4 == 3) ClearRhoCheckMemo();
      ++checks;
      scenes::FaultScenarioSpec spec;
      spec.actuators.resize(2);
      spec.actuators[0].segments = {{0, jump, "0.5+0.7*sin(3*t)", "0"},
                                    {jump, scenes::kForever, "1.05-0.1*cos(2*t)+0.2*q1", "0"}};
      spec.actuators[1].segments = {{0.1, jump, "0.3-0.4*sin(t)", "0"}};
      auto a = scenes::FaultModel::Create(spec, 2);
      auto b = scenes::FaultModel::Create(spec, 2);
      ASSERT_TRUE(a.ok() && b.ok());
      const std::vector<RhoViolation> expected = RhoViolationsTickByTick(**a, 2, h, ticks, q0, dq0);
      const std::vector<RhoViolation> found = *CheckRhoProfiles(**b, 2, h, ticks, q0, dq0);
      ASSERT_FALSE(expected.empty());
      ASSERT_EQ(found.size(), expected.size()) << "q1 " << q1 << " jump " << jump;
      for (std::size_t j = 0; j < found.size(); ++j) {
        SCOPED_TRACE(::testing::Message() << "q1 " << q1 << " jump " << jump << " #" << j);
        EXPECT_EQ(found[j].actuator, expected[j].actuator);
        EXPECT_EQ(found[j].non_positive, expected[j].non_positive);
        EXPECT_EQ(found[j].first_time, expected[j].first_time);
        EXPECT_EQ(found[j].last_time, expected[j].last_time);
        EXPECT_EQ(found[j].worst, expected[j].worst);
      }
    }
  }
}

// A constant ρ is checked once, whatever the run's length: 10^15 control ticks (sampling each
// would not finish) give the violation over the whole run at once.
TEST(Controllability, ThePreRunCheckOfConstantPiecesDoesNotGrowWithTheRun) {
  scenes::FaultScenarioSpec spec;
  spec.actuators.resize(2);
  spec.actuators[0].segments = {{0, 5, "0.5", "0"}, {5, scenes::kForever, "-0.5", "0"}};
  spec.actuators[1].segments = {{0, scenes::kForever, "1.2", "0"}};
  auto faults = scenes::FaultModel::Create(spec, 2);
  ASSERT_TRUE(faults.ok());
  constexpr std::int64_t kTicks = 1'000'000'000'000'000;
  const double h = 1e-6;
  const std::vector<RhoViolation> found =
      *CheckRhoProfiles(**faults, 2, h, kTicks, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2));
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].actuator, 0);
  EXPECT_TRUE(found[0].non_positive);
  EXPECT_NEAR(found[0].first_time, 5.0, 1e-9);
  EXPECT_EQ(found[0].last_time, static_cast<double>(kTicks - 1) * h);
  EXPECT_EQ(found[0].worst, -0.5);
  EXPECT_EQ(found[1].actuator, 1);
  EXPECT_FALSE(found[1].non_positive);
  EXPECT_EQ(found[1].first_time, 0.0);
  EXPECT_EQ(found[1].worst, 1.2);
}

// The check of a long run is cancellable: asked to stop at its third poll, it ends with
// CANCELLED after sampling two calls' worth of ticks, and what it had sampled of the profile is
// not kept half-done (the memo's later check gives the full answer).
TEST(RhoCheck, ACancelledCheckStopsAtItsNextPollAndLeavesTheMemoWhole) {
  ClearRhoCheckMemo();
  scenes::FaultScenarioSpec spec;
  spec.actuators.resize(1);
  spec.actuators[0].segments = {{0, scenes::kForever, "1+0.5*sin(t)", "0"}};
  auto faults = scenes::FaultModel::Create(spec, 1);
  ASSERT_TRUE(faults.ok());
  // Within the memo's reach (67 M ticks), ~2 s of checking uncached.
  constexpr std::int64_t kTicks = 50'000'000;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
  int polls = 0;
  const auto cancelled = [&polls] { return ++polls > 2; };
  const auto stopped = CheckRhoProfiles(**faults, 1, 1e-5, kTicks, zero, zero, cancelled);
  EXPECT_EQ(stopped.status().code(), absl::StatusCode::kCancelled);
  EXPECT_NE(stopped.status().message().find("cancelled while checking faults.actuators[0]'s rho"),
            std::string_view::npos)
      << stopped.status();
  EXPECT_EQ(polls, 3);
  // The same profile and h over a short horizon, after the cancelled check: as from an empty
  // memo.
  const auto after = CheckRhoProfiles(**faults, 1, 1e-5, 5000, zero, zero);
  ClearRhoCheckMemo();
  const auto fresh = CheckRhoProfiles(**faults, 1, 1e-5, 5000, zero, zero);
  ASSERT_TRUE(after.ok() && fresh.ok());
  ASSERT_EQ(after->size(), 1u);
  ASSERT_EQ(fresh->size(), 1u);
  EXPECT_EQ((*after)[0].first_time, (*fresh)[0].first_time);
  EXPECT_EQ((*after)[0].last_time, (*fresh)[0].last_time);
  EXPECT_EQ((*after)[0].worst, (*fresh)[0].worst);
}

// The measurement only observes: the trajectory is the same bits with it on and off.
TEST(Controllability, MeasuringDoesNotChangeTheRun) {
  auto scenario = scenarios::FindPreset("paper-arm3");
  ASSERT_TRUE(scenario.ok());
  scenario->options.duration = 0.05;
  scenario->options.decimation = 1;
  std::vector<double> q[2];
  for (AlphaKind alpha : {AlphaKind::kOff, AlphaKind::kInertia}) {
    scenario->options.controllability.alpha = alpha;
    auto sim = Simulation::Create(*scenario);
    ASSERT_TRUE(sim.ok()) << sim.status();
    Trajectory tr(**sim);
    const RunResult r = (*sim)->Run(&tr);
    ASSERT_EQ(r.reason, EndReason::kCompleted);
    EXPECT_EQ(r.controllability.measured, alpha != AlphaKind::kOff);
    ASSERT_NE(tr.column("q"), nullptr);
    q[alpha == AlphaKind::kOff ? 0 : 1] = *tr.column("q");
  }
  EXPECT_EQ(q[0], q[1]);
}

}  // namespace
}  // namespace armbench::sim
