// The paper's claims, reproduced from the presets with their own parameters. If one fails, the
// code is not bent to make it pass: the failure is a finding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "controllers/sliding_mode.h"
#include "scenarios/presets.h"
#include "sim/simulation.h"

namespace armbench::sim {
namespace {

// A recorded column by name; the run must have it.
const std::vector<double>& Col(const Trajectory& tr, std::string_view name) {
  const std::vector<double>* column = tr.column(name);
  EXPECT_NE(column, nullptr) << name;
  static const std::vector<double> kNone;
  return column != nullptr ? *column : kNone;
}

struct PaperRun {
  RunResult result;
  Trajectory trajectory;
};

// `preset` run with its tuning of the law named `controller`; measure: Assumption 4 with the
// preset's α along the run (its cost is only paid when asked).
PaperRun RunPreset(std::string_view preset, std::string_view controller, bool measure = true) {
  auto scenario = scenarios::FindPreset(preset);
  EXPECT_TRUE(scenario.ok());
  auto tuned = scenarios::TunedController(controller, preset);
  EXPECT_TRUE(tuned.ok()) << tuned.status();
  scenario->controller = *tuned;
  if (!measure) scenario->options.controllability.alpha = scenarios::AlphaKind::kOff;
  auto sim = Simulation::Create(*scenario);
  EXPECT_TRUE(sim.ok()) << sim.status();
  PaperRun run;
  run.trajectory = Trajectory(**sim);
  run.result = (*sim)->Run(&run.trajectory);
  return run;
}

double ValueAt(const std::vector<double>& column, const Trajectory& tr, double t) {
  const std::vector<double>& ts = Col(tr, "t");
  const auto k = static_cast<std::size_t>(std::lower_bound(ts.begin(), ts.end(), t) - ts.begin());
  return column[std::min(k, column.size() - 1)];
}

// The paper's claims that a run's metrics express (tracking errors, Assumption 4's margins and
// violation times, the laws compared) are bench/paper.yaml's, checked once over their whole
// horizons by make test (client.readme_quick_start); here are those that need the trajectory or the
// run's own diagnosis (ζ's lobe, the divergence's cause, the step size), and the
// sliding-mode law's boundary layer.

// Section IV-B, Figs. 1–4: both control directions converge with the same parameters (the error:
// bench/paper.yaml's mimo2 cases), and the adaptive states stay bounded. Boundedness cannot be proven in 20 s; what is checked: ζ settles
// inside one lobe of ħ = exp(0.07ζ²)cos(0.1πζ) (ħ never changes sign again: ζ < 15 for b = +1,
// whose lobe is (5, 15), ζ < 5 for b = −1) with ζ̇ ∝ ‖s‖² slowing down, and θ̂ creeps at under
// 5e-3 /s by the end (measured: b = +1 1.2e-4 /s, b = −1 2.2e-3 /s).
struct Mimo2Case {
  const char* preset;
  double lobe_end;  // the next zero of cos(0.1πζ) above where ζ settles
};

class PaperMimo2 : public ::testing::TestWithParam<Mimo2Case> {};

TEST_P(PaperMimo2, ProposedConvergesWithBoundedAdaptiveStates) {
  const PaperRun run = RunPreset(GetParam().preset, "proposed");
  ASSERT_EQ(run.result.reason, EndReason::kCompleted) << run.result.detail;
  const Trajectory& tr = run.trajectory;
  const double zeta_end = Col(tr, "zeta").back(), theta_end = Col(tr, "theta_hat").back();
  ASSERT_TRUE(std::isfinite(zeta_end) && std::isfinite(theta_end));
  const std::vector<double>& zeta = Col(tr, "zeta");
  const double zeta_10 = ValueAt(zeta, tr, 10.0), zeta_15 = ValueAt(zeta, tr, 15.0);
  EXPECT_LE(zeta_end - zeta_15, zeta_15 - zeta_10);
  EXPECT_LT((theta_end - ValueAt(Col(tr, "theta_hat"), tr, 15.0)) / 5.0, 5e-3);
  // Assumption 4 along the run (its margins: bench/paper.yaml) is measured in the direction
  // the law found.
  const ControllabilityResult& a4 = run.result.controllability;
  ASSERT_TRUE(a4.measured);
  EXPECT_EQ(a4.direction, GetParam().lobe_end == 15.0 ? 1 : -1);
}

INSTANTIATE_TEST_SUITE_P(BothDirections, PaperMimo2,
                         ::testing::Values(Mimo2Case{"paper-mimo2", 15.0},
                                           Mimo2Case{"paper-mimo2-reversed", 5.0}),
                         [](const ::testing::TestParamInfo<Mimo2Case>& test) {
                           const bool reversed =
                               std::string_view(test.param.preset).ends_with("reversed");
                           return std::string(reversed ? "Reversed" : "Forward");
                         });

// The reversed-polarity divergence at t ≈ 5.695 s (the same at dt 1e-5, 5e-6, 2e-6) is not the
// step: with b = −1, ζ had settled at ≈ 2.9, inside the lobe [0, 5) where ħ > 0 stabilises; the
// fault at t = 5 s makes ‖s‖ grow, ζ̇ = σ1·sᵀη climbs past ζ = 5 where ħ changes sign, and the
// loop becomes a positive feedback whose gain grows as exp(0.07ζ²) (ζ = 11.4, ħ = −7.8e3 at the
// end): the Nussbaum lobe.
TEST(PaperArm3, ReversedPolarityLeavesTheNussbaumLobeAfterTheFault) {
  auto scenario = scenarios::FindPreset("paper-arm3");
  ASSERT_TRUE(scenario.ok());
  scenario->options.duration = 6.0;
  scenario->options.controllability.alpha = scenarios::AlphaKind::kOff;
  scenario->faults.polarity = -1.0;
  auto sim = Simulation::Create(*scenario);
  ASSERT_TRUE(sim.ok());
  const RunResult r = (*sim)->Run(nullptr);
  ASSERT_EQ(r.reason, EndReason::kDiverged);
  EXPECT_NEAR(r.end_time, 5.695, 0.005);
  EXPECT_EQ(r.cause, DivergenceCause::kNussbaumLobe) << r.detail;
  EXPECT_NE(r.detail.find("zeta left its stabilising lobe at t = 5.649"), std::string::npos)
      << r.detail;
  EXPECT_NE(r.detail.find("a smaller dt will not help"), std::string::npos) << r.detail;
  EXPECT_EQ(r.detail.find("compare a smaller dt"), std::string::npos) << r.detail;
}

// The step-size finding, pinned: at dt = 1e-4 the Nussbaum transient overshoots (ζ past 11,
// |ħ| ≈ 1e4) and the discrete loop diverges within 0.05 s; at half that step it completes and
// converges. The product reports the divergence with ζ, ħ and the hint to compare a smaller dt.
TEST(PaperArm3, ProposedDivergesAtDt1e4AndConvergesAtHalfTheStep) {
  auto scenario = scenarios::FindPreset("paper-arm3");
  ASSERT_TRUE(scenario.ok());
  scenario->options.duration = 1.0;
  scenario->options.dt = 1e-4;
  scenario->options.decimation = 1;
  auto coarse = Simulation::Create(*scenario);
  ASSERT_TRUE(coarse.ok());
  const RunResult diverged = (*coarse)->Run(nullptr);
  EXPECT_EQ(diverged.reason, EndReason::kDiverged);
  EXPECT_LT(diverged.end_time, 0.05);
  ASSERT_TRUE(diverged.metrics.Find("max_zeta").has_value());
  EXPECT_GT(*diverged.metrics.Find("max_zeta"), 11.0);
  EXPECT_NE(diverged.detail.find("compare a smaller dt"), std::string::npos) << diverged.detail;
  EXPECT_EQ(diverged.cause, DivergenceCause::kStep) << diverged.detail;

  scenario->options.dt = 5e-5;
  auto fine = Simulation::Create(*scenario);
  ASSERT_TRUE(fine.ok());
  const RunResult completed = (*fine)->Run(nullptr);
  EXPECT_EQ(completed.reason, EndReason::kCompleted) << completed.detail;
  ASSERT_TRUE(completed.metrics.Find("max_zeta").has_value());
  EXPECT_LT(*completed.metrics.Find("max_zeta"), 7.0);
}

// Slotine & Li's boundary-layer guarantee for the sliding-mode law on the paper's arm study (its
// faults and disturbance, the law's defaults λ = 20, K = 200 N·m, Φ = 0.1 rad/s): once every
// |s_i| ≤ Φ, |e_i| ≤ Φ/λ = 5e-3 rad. K·ρ_min = 200·0.15 = 30 N·m exceeds the torque the fault
// takes away from the nominal model's u (gravity ≈ 22 N·m at joint 1, times 1 − ρ), so the layer
// is reached and kept through the jump at 5 s; the tail (last 25%, t ≥ 15 s) is then within the
// bound (measured: 8.2e-4 rad, at dt = 1e-5 and 1e-4 alike to 0.1%). dt = 1e-4 here: the
// preset's 1e-5 is for the proposed law's stiff Nussbaum transient (docs/choices.md), which this
// law has not. A thicker layer trades accuracy for smoothness: Φ = 0.4 gives a larger tail error
// (measured 3.3e-3 rad), still within its own Φ/λ = 0.02 rad.
TEST(PaperArm3, SlidingModeTracksWithinTheBoundaryLayerThroughTheFaults) {
  const auto tail_error = [](double phi) {
    auto scenario = scenarios::FindPreset("paper-arm3");
    EXPECT_TRUE(scenario.ok());
    scenario->controller = *scenarios::TunedController("sliding_mode", "paper-arm3");
    scenario->controller.params.As<controllers::SlidingModeParams>().phi = phi;
    scenario->options.dt = 1e-4;
    scenario->options.decimation = 10;
    auto sim = Simulation::Create(*scenario);
    EXPECT_TRUE(sim.ok()) << sim.status();
    const RunResult r = (*sim)->Run(nullptr);
    EXPECT_EQ(r.reason, EndReason::kCompleted) << r.detail;
    return r.metrics.max_abs_e_tail.value_or(1e9);
  };
  const controllers::SlidingModeParams defaults;
  const double thin = tail_error(defaults.phi);
  EXPECT_LT(thin, defaults.phi / defaults.lambda);
  const double thick = tail_error(4 * defaults.phi);
  EXPECT_LT(thick, 4 * defaults.phi / defaults.lambda);
  EXPECT_GT(thick, thin);
}

TEST(PaperMimo2, SlidingModeRefusesAPlantWithoutANominalModel) {
  auto scenario = scenarios::FindPreset("paper-mimo2");
  ASSERT_TRUE(scenario.ok());
  scenario->controller = *scenarios::TunedController("sliding_mode", "paper-mimo2");
  auto sim = Simulation::Create(*scenario);
  ASSERT_FALSE(sim.ok());
  EXPECT_EQ(sim.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(sim.status().message(),
            "controller.sliding_mode: needs the plant's nominal rigid-body model (an arm scene); "
            "this plant has none");
}

}  // namespace
}  // namespace armbench::sim
