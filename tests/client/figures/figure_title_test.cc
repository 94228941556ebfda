// The figures' caption: the preset and every field of the runs that differs from it, in --set's
// syntax; controller parameters common to every run of a kind in the title, the others in the
// legend entries their labels do not already say.
#include "client/figures/figure_title.h"

#include <gtest/gtest.h>

#include <vector>

#include "absl/strings/str_cat.h"

namespace armbench::client {
namespace {

v1::Preset Preset() {
  v1::Preset p;
  p.set_name("paper-mimo2");
  p.mutable_scenario()->set_preset("paper-mimo2");
  p.mutable_scenario()->mutable_options()->set_duration(10);
  p.mutable_scenario()->mutable_faults()->set_polarity(v1::POLARITY_POSITIVE);
  p.mutable_scenario()->mutable_controller()->mutable_proposed()->set_k(100);
  p.add_controllers()->mutable_proposed()->set_k(100);
  p.add_controllers()->mutable_pd()->set_kp(20);
  return p;
}

// A run of the preset's scenario, labelled `label`, with the proposed law at gain k (pd when
// k < 0) and the polarity reversed.
RunRecord RunOf(const v1::Preset& preset, const std::string& label, double k) {
  RunRecord run;
  run.label = label;
  *run.header.mutable_scenario() = preset.scenario();
  run.header.mutable_scenario()->mutable_faults()->set_polarity(v1::POLARITY_NEGATIVE);
  v1::Controller* controller = run.header.mutable_scenario()->mutable_controller();
  if (k < 0) {
    controller->mutable_pd()->set_kp(20);
  } else {
    controller->mutable_proposed()->set_k(k);
  }
  return run;
}

TEST(CaptionFigures, TheTitleIsThePresetAndWhatTheRunsChange) {
  const v1::Preset preset = Preset();
  const FigureCaption caption = CaptionFigures(&preset, "", {RunOf(preset, "proposed", 100)});
  EXPECT_EQ(caption.title, "paper-mimo2, faults.polarity=negative");
  EXPECT_EQ(caption.label_notes, std::vector<std::string>{""});
}

TEST(CaptionFigures, AParameterEveryRunOfAKindHasIsInTheTitleTheOthersInTheLegend) {
  const v1::Preset preset = Preset();
  // Every proposed run at k = 50 (a --set): the title says it once.
  FigureCaption caption = CaptionFigures(
      &preset, "",
      {RunOf(preset, "proposed", 50), RunOf(preset, "proposed#2", 50), RunOf(preset, "pd", -1)});
  EXPECT_EQ(caption.title, "paper-mimo2, faults.polarity=negative, controller.proposed.k=50");
  EXPECT_EQ(caption.label_notes, (std::vector<std::string>{"", "", ""}));
  // Variants: the one whose label does not say its k gets it in its legend entry.
  caption = CaptionFigures(&preset, "",
                           {RunOf(preset, "proposed", 100), RunOf(preset, "proposed:k=50", 50),
                            RunOf(preset, "proposed#2", 50)});
  EXPECT_EQ(caption.title, "paper-mimo2, faults.polarity=negative");
  EXPECT_EQ(caption.label_notes, (std::vector<std::string>{"", "", "k=50"}));
}

TEST(CaptionFigures, AScenarioFileAndAStandaloneScenarioAreNamed) {
  const v1::Preset preset = Preset();
  EXPECT_EQ(CaptionFigures(&preset, "dir/mine.yaml", {RunOf(preset, "proposed", 100)}).title,
            "paper-mimo2 (scenario file mine.yaml), faults.polarity=negative");
  EXPECT_EQ(CaptionFigures(nullptr, "dir/mine.yaml", {RunOf(preset, "proposed", 100)}).title,
            "standalone scenario mine.yaml (no preset)");
  EXPECT_EQ(CaptionFigures(nullptr, "", {}).title, "standalone scenario (no preset)");
}

// A parameter moved by --set (params.t_fault=7): the title names it, not the segment times bound
// to it; an unbound field that differs is still named.
TEST(CaptionFigures, TheTitleNamesAParameterInsteadOfTheFieldsBoundToIt) {
  v1::Preset preset = Preset();
  v1::Scenario* s = preset.mutable_scenario();
  (*s->mutable_params())["t_fault"] = 3;
  for (int i = 0; i < 2; ++i) {
    v1::ActuatorFaults* a = s->mutable_faults()->add_actuators();
    a->add_segments()->set_t_end(3);
    a->add_segments()->set_t_start(3);
    (*s->mutable_bindings())[absl::StrCat("faults.actuators.", i, ".segments.0.t_end")] = "t_fault";
    (*s->mutable_bindings())[absl::StrCat("faults.actuators[", i, "].segments[1].t_start")] =
        "t_fault";
  }
  RunRecord run;
  run.label = "proposed";
  *run.header.mutable_scenario() = preset.scenario();
  v1::Scenario* moved = run.header.mutable_scenario();
  (*moved->mutable_params())["t_fault"] = 7;
  for (v1::ActuatorFaults& a : *moved->mutable_faults()->mutable_actuators()) {
    a.mutable_segments(0)->set_t_end(7);
    a.mutable_segments(1)->set_t_start(7);
  }
  moved->mutable_faults()->mutable_actuators(1)->mutable_segments(1)->set_rho("0.5");
  EXPECT_EQ(CaptionFigures(&preset, "", {run}).title,
            "paper-mimo2, faults.actuators.1.segments.1.rho='0.5', params.t_fault=7");
}

}  // namespace
}  // namespace armbench::client
