// Divergence explained by its cause: each known way a preset run diverges, run on the presets,
// must name the cause the evidence shows and must not suggest a smaller dt where that will not
// help (checked by re-running at dt/2 with confirm_divergence).
#include "sim/divergence.h"

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <span>
#include <string>

#include "controllers/proposed.h"
#include "scenarios/presets.h"
#include "sim/simulation.h"

namespace armbench::sim {
namespace {


RunResult RunCase(std::string_view preset, std::string_view controller, double duration,
              const std::function<void(scenarios::Scenario&)>& edit,
              std::vector<std::string>* warnings = nullptr) {
  auto scenario = scenarios::FindPreset(preset);
  EXPECT_TRUE(scenario.ok());
  auto tuned = scenarios::TunedController(controller, scenario->name);
  EXPECT_TRUE(tuned.ok()) << tuned.status();
  scenario->controller = *tuned;
  scenario->options.duration = duration;
  scenario->options.controllability.alpha = scenarios::AlphaKind::kOff;
  edit(*scenario);
  auto sim = Simulation::Create(*scenario);
  EXPECT_TRUE(sim.ok()) << sim.status();
  if (warnings != nullptr) *warnings = (*sim)->warnings();
  return (*sim)->Run(nullptr);
}

int Count(const std::string& text, std::string_view what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
    ++n;
  }
  return n;
}

// dt = 1e-4 on paper-arm3: the Nussbaum transient's gain outgrows the explicit step (Γ ≫ 2);
// at dt/2 the run completes, which the option confirms.
TEST(Divergence, TheStepIsNamedWhenTheLoopGainOutgrowsDtAndHalfTheStepConfirmsIt) {
  const RunResult r = RunCase("paper-arm3", "proposed", 0.2, [](scenarios::Scenario& s) {
    s.options.dt = 1e-4;
    s.options.confirm_divergence = true;
  });
  ASSERT_EQ(r.reason, EndReason::kDiverged);
  EXPECT_EQ(r.cause, DivergenceCause::kStep) << r.detail;
  EXPECT_NE(r.detail.find("compare a smaller dt"), std::string::npos) << r.detail;
  EXPECT_NE(r.detail.find("re-run at dt/2 = 5e-05 s: completed: the step was the cause"),
            std::string::npos)
      << r.detail;
  EXPECT_EQ(Count(r.detail, "zeta ="), 1) << r.detail;  // ζ and ħ once
  EXPECT_EQ(Count(r.detail, "hbar ="), 1) << r.detail;
}

// dt = 1e-5 with a control period of 1e-4: the ZOH, not the step. Half the step diverges too.
TEST(Divergence, TheControlPeriodIsNamedWhenTheHoldIsTooLong) {
  const RunResult r = RunCase("paper-arm3", "proposed", 0.3, [](scenarios::Scenario& s) {
    s.options.control_period = 1e-4;
    s.options.confirm_divergence = true;
  });
  ASSERT_EQ(r.reason, EndReason::kDiverged);
  EXPECT_EQ(r.cause, DivergenceCause::kHold) << r.detail;
  EXPECT_NE(r.detail.find("a smaller dt will not help, a shorter control period will"),
            std::string::npos)
      << r.detail;
  EXPECT_EQ(r.detail.find("compare a smaller dt"), std::string::npos) << r.detail;
  EXPECT_NE(r.detail.find("re-run at dt/2 = 5e-06 s: diverged too"), std::string::npos)
      << r.detail;
}

// |u_a| ≤ 50 N·m: u_a pinned while ζ winds up (ħ reaches ≈ 1e305).
TEST(Divergence, SaturationWindUpIsNamed) {
  const RunResult r = RunCase("paper-arm3", "proposed", 2.0, [](scenarios::Scenario& s) {
    s.faults.saturation_limits = {50, 50, 50};
  });
  ASSERT_EQ(r.reason, EndReason::kDiverged);
  EXPECT_EQ(r.cause, DivergenceCause::kSaturation) << r.detail;
  EXPECT_NE(r.detail.find("pinned at the 50 N·m limit"), std::string::npos) << r.detail;
  EXPECT_NE(r.detail.find("saturation wind-up; a smaller dt will not help"), std::string::npos)
      << r.detail;
}

// ρ2 = −0.5 from t = 2 s: the pre-run check warns, the run goes ahead, diverges, and the reason
// is the assumption.
TEST(Divergence, ANegativeRhoIsWarnedBeforeTheRunAndNamedAsTheCause) {
  std::vector<std::string> warnings;
  const RunResult r = RunCase(
      "paper-arm3", "proposed", 4.0,
      [](scenarios::Scenario& s) {
        s.faults.actuators[1].segments = {{0, 2, "0.9+0.1*sin(t)", "0.01*cos(t)"},
                                          {2, scenes::kForever, "-0.5", "0.01*cos(t)"}};
      },
      &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("faults.actuators[1]: rho2 <= 0 at the control ticks from t = 2 s"),
            std::string::npos)
      << warnings[0];
  ASSERT_EQ(r.reason, EndReason::kDiverged);
  EXPECT_GT(r.end_time, 2.0);
  EXPECT_EQ(r.cause, DivergenceCause::kAssumption) << r.detail;
  EXPECT_NE(r.detail.find("rho2 <= 0 from t = 2 s"), std::string::npos) << r.detail;
}

// A known-direction law on reversed actuators: the polarity, and no "zeta = nan" for a law
// without ζ.
TEST(Divergence, AKnownDirectionLawOnReversedActuatorsIsNamed) {
  const RunResult r = RunCase("paper-mimo2-reversed", "proposed_known", 1.0,
                          [](scenarios::Scenario&) {});
  ASSERT_EQ(r.reason, EndReason::kDiverged);
  EXPECT_EQ(r.cause, DivergenceCause::kReversedPolarity) << r.detail;
  EXPECT_EQ(r.detail.find("nan"), std::string::npos) << r.detail;
  EXPECT_EQ(r.detail.find("zeta"), std::string::npos) << r.detail;
}

// A law that declares no signals of its own (pd: no s, no ζ, no ħ) on reversed actuators: the
// evidence is its tracking error, and nothing of a Nussbaum law is printed.
TEST(Divergence, ALawWithoutDeclaredSignalsShowsItsErrorAndNoNussbaumState) {
  const RunResult r = RunCase("paper-arm3", "pd", 2.0, [](scenarios::Scenario& s) {
    s.faults.polarity = -1;
  });
  ASSERT_EQ(r.reason, EndReason::kDiverged);
  EXPECT_EQ(r.cause, DivergenceCause::kReversedPolarity) << r.detail;
  EXPECT_NE(r.detail.find("||e|| went from"), std::string::npos) << r.detail;
  EXPECT_EQ(r.detail.find("nan"), std::string::npos) << r.detail;
  EXPECT_EQ(r.detail.find("zeta"), std::string::npos) << r.detail;
  EXPECT_EQ(r.detail.find("hbar"), std::string::npos) << r.detail;
}

// The proposed law behind other signal declarations: its own signals in their order, under the
// names and roles given.
class Redeclared final : public controllers::Controller {
 public:
  Redeclared(std::unique_ptr<controllers::Controller> law,
             std::span<const controllers::StateInfo> states)
      : law_(std::move(law)), states_(states) {}
  int dof() const override { return law_->dof(); }
  void reset() override { law_->reset(); }
  std::span<const controllers::StateInfo> states() const override { return states_; }
  void compute(const controllers::ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
               std::span<double> states) override {
    law_->compute(in, h, u, states);
  }

 private:
  std::unique_ptr<controllers::Controller> law_;
  std::span<const controllers::StateInfo> states_;
};

// The first case (dt = 1e-4 on paper-arm3) with the proposed law's signals declared as `states`.
RunResult RunRedeclared(std::span<const controllers::StateInfo> states) {
  auto scenario = scenarios::FindPreset("paper-arm3");
  EXPECT_TRUE(scenario.ok());
  scenario->options.duration = 0.2;
  scenario->options.dt = 1e-4;
  scenario->options.controllability.alpha = scenarios::AlphaKind::kOff;
  auto law = controllers::Proposed::Create(
      scenarios::Tuning(**controllers::FindController("proposed"), scenario->name)
          .As<controllers::ProposedParams>(),
      3);
  EXPECT_TRUE(law.ok()) << law.status();
  EXPECT_EQ((*law)->states().size(), states.size());
  auto sim = Simulation::Create(*scenario, std::make_unique<Redeclared>(*std::move(law), states));
  EXPECT_TRUE(sim.ok()) << sim.status();
  return (*sim)->Run(nullptr);
}

// The diagnosis finds a law's evidence by the roles of its signals, not by their names: under
// other names the proposed law's step divergence is still explained by its loop gain with ζ and ħ;
// under its own names but without roles none of them is found.
TEST(Divergence, TheLawsEvidenceIsFoundByTheRolesOfItsSignals) {
  using controllers::StateKind;
  using controllers::StateRole;
  using controllers::Width;
  static constexpr controllers::StateInfo kRenamed[] = {
      {"sigma", Width::kPerJoint, {.position = 1, .time = -1}, StateKind::kDerived, "s",
       StateRole::kSlidingVariable},
      {"search", Width::kScalar, {}, StateKind::kAdaptive, "ζ", StateRole::kNussbaumArgument},
      {"estimate", Width::kScalar, {}, StateKind::kAdaptive, "θ̂", StateRole::kAdaptiveGain},
      {"direction", Width::kScalar, {}, StateKind::kDerived, "ħ", StateRole::kNussbaumGain},
  };
  const RunResult renamed = RunRedeclared(kRenamed);
  ASSERT_EQ(renamed.reason, EndReason::kDiverged);
  EXPECT_EQ(renamed.cause, DivergenceCause::kStep) << renamed.detail;
  EXPECT_EQ(Count(renamed.detail, "zeta ="), 1) << renamed.detail;
  EXPECT_EQ(Count(renamed.detail, "hbar ="), 1) << renamed.detail;

  static constexpr controllers::StateInfo kNoRoles[] = {
      {"s", Width::kPerJoint, {.position = 1, .time = -1}, StateKind::kDerived, "s"},
      {"zeta", Width::kScalar, {}, StateKind::kAdaptive, "ζ"},
      {"theta_hat", Width::kScalar, {}, StateKind::kAdaptive, "θ̂"},
      {"hbar", Width::kScalar, {}, StateKind::kDerived, "ħ"},
  };
  const RunResult unnamed = RunRedeclared(kNoRoles);
  ASSERT_EQ(unnamed.reason, EndReason::kDiverged);
  EXPECT_NE(unnamed.cause, DivergenceCause::kStep) << unnamed.detail;
  EXPECT_EQ(unnamed.detail.find("zeta ="), std::string::npos) << unnamed.detail;
  EXPECT_EQ(unnamed.detail.find("hbar ="), std::string::npos) << unnamed.detail;
}

}  // namespace
}  // namespace armbench::sim
