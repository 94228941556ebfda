// The paper's claims, reproduced from the presets with their own parameters. If one fails, the
// code is not bent to make it pass: the failure is a finding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "scenes/presets.h"
#include "sim/simulation.h"

namespace armbench::sim {
namespace {

using controllers::ControllerKind;

struct PaperRun {
  RunResult result;
  Trajectory trajectory{0};
};

PaperRun RunPreset(std::string_view preset, ControllerKind controller) {
  auto scenario = scenes::FindPreset(preset);
  EXPECT_TRUE(scenario.ok());
  scenario->controller = controller;
  auto sim = Simulation::Create(*scenario);
  EXPECT_TRUE(sim.ok()) << sim.status();
  PaperRun run;
  run.trajectory = Trajectory((*sim)->dof(), (*sim)->expected_samples());
  run.result = (*sim)->Run(&run.trajectory);
  return run;
}

// max ‖e‖ over samples with t ≥ from.
double MaxErrorNormAfter(const Trajectory& tr, double from) {
  double worst = 0;
  const int m = tr.dof();
  for (std::int64_t k = 0; k < tr.size(); ++k) {
    if (tr.t[k] < from) continue;
    double e2 = 0;
    for (int i = 0; i < m; ++i) e2 += tr.e[m * k + i] * tr.e[m * k + i];
    worst = std::max(worst, std::sqrt(e2));
  }
  return worst;
}

double ValueAt(const std::vector<double>& column, const Trajectory& tr, double t) {
  const auto k = static_cast<std::size_t>(std::lower_bound(tr.t.begin(), tr.t.end(), t) - tr.t.begin());
  return column[std::min(k, column.size() - 1)];
}

// Section IV-B, Figs. 1–4: both control directions converge with the same parameters, and the
// adaptive states ζ, θ̂ stay bounded (they have stopped moving by the end).
class PaperMimo2 : public ::testing::TestWithParam<const char*> {};

TEST_P(PaperMimo2, ProposedConvergesWithBoundedAdaptiveStates) {
  const PaperRun run = RunPreset(GetParam(), ControllerKind::kProposed);
  ASSERT_EQ(run.result.reason, EndReason::kCompleted) << run.result.detail;
  EXPECT_LT(MaxErrorNormAfter(run.trajectory, 15.0), 5e-3);
  const Trajectory& tr = run.trajectory;
  const double zeta_end = tr.zeta.back(), theta_end = tr.theta_hat.back();
  ASSERT_TRUE(std::isfinite(zeta_end) && std::isfinite(theta_end));
  EXPECT_LT(zeta_end - ValueAt(tr.zeta, tr, 15.0), 1e-3 * std::max(1.0, std::abs(zeta_end)));
  EXPECT_LT(theta_end - ValueAt(tr.theta_hat, tr, 15.0), 1e-3 * std::max(1.0, theta_end));
}

INSTANTIATE_TEST_SUITE_P(BothDirections, PaperMimo2,
                         ::testing::Values("paper-mimo2", "paper-mimo2-reversed"));

// Section V-B, Figs. 9–10: the proposed law tracks the faulty arm asymptotically.
TEST(PaperArm3, ProposedCompletesAndConverges) {
  const PaperRun run = RunPreset("paper-arm3", ControllerKind::kProposed);
  ASSERT_EQ(run.result.reason, EndReason::kCompleted) << run.result.detail;
  ASSERT_TRUE(run.result.metrics.max_abs_e_tail.has_value());
  EXPECT_LT(*run.result.metrics.max_abs_e_tail, 5e-3);
}

// The comparison the paper draws with Song–Huang 2016: after the fault jump, (ru2) with an
// integrable ν and the ‖s‖ term tracks better than the constant-ν baseline.
TEST(PaperArm3, KnownDirectionLawBeatsSongHuangAfterTheFault) {
  const PaperRun proposed_known = RunPreset("paper-arm3", ControllerKind::kProposedKnown);
  const PaperRun song_huang = RunPreset("paper-arm3", ControllerKind::kSongHuang);
  ASSERT_EQ(proposed_known.result.reason, EndReason::kCompleted);
  ASSERT_EQ(song_huang.result.reason, EndReason::kCompleted);
  EXPECT_LT(*proposed_known.result.metrics.rms_e_post_fault,
            *song_huang.result.metrics.rms_e_post_fault);
}

}  // namespace
}  // namespace armbench::sim
