// The stability command's pieces: the request it sends, its table, its gnuplot script.
#include "client/stability.h"
#include "client/figures/stability_figures.h"
#include "sim/palette.h"

#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"

namespace armbench::client {
namespace {

using sim::StyleOf;

v1::StabilityResponse Answer() {
  v1::StabilityResponse r;
  r.set_metric("max_abs_e_tail");
  r.set_tolerance(1e-3);
  v1::StabilityResult* result = r.add_results();
  result->set_label("proposed");
  v1::StabilityStudy* dt = result->mutable_dt();
  dt->set_variable("dt");
  dt->set_reference_metric(5e-4);
  dt->set_largest_passing(7.07e-5);
  dt->set_smallest_failing(8.4e-5);
  dt->set_note("largest passing dt = 7.07e-05 s");
  for (auto [value, diverged] : {std::pair{1e-5, false}, {7.07e-5, false}, {8.4e-5, true}}) {
    v1::StabilityPoint* p = dt->add_points();
    p->set_value(value);
    p->set_reason(diverged ? v1::END_REASON_DIVERGED : v1::END_REASON_COMPLETED);
    if (!diverged) p->set_metric(5e-4);
    p->set_passes(!diverged);
    if (diverged) p->set_cause("step");
  }
  return r;
}

TEST(StabilityClient, TheRequestCarriesTheScenarioTheRunsAndOnlyTheGivenSettings) {
  v1::CompareRequest compare;
  compare.set_preset("paper-arm3");
  compare.mutable_options()->set_duration(1.0);
  compare.add_runs()->set_label("proposed");
  StabilitySettings settings;
  settings.dt_high = 2e-4;
  settings.skip_control_period = true;
  const v1::StabilityRequest r = ToStabilityRequest(compare, settings);
  EXPECT_EQ(r.preset(), "paper-arm3");
  EXPECT_EQ(r.options().duration(), 1.0);
  ASSERT_EQ(r.runs_size(), 1);
  EXPECT_EQ(r.runs(0).label(), "proposed");
  EXPECT_FALSE(r.dt().has_low());  // the server's default
  EXPECT_EQ(r.dt().high(), 2e-4);
  EXPECT_TRUE(r.skip_control_period());
  EXPECT_FALSE(r.has_tolerance());
  EXPECT_TRUE(r.metric().empty());
}

TEST(StabilityClient, TheTableGivesTheBoundsAndEveryRun) {
  const std::string table = FormatStabilityTable(Answer());
  EXPECT_NE(table.find("proposed    dt     7.07e-05             8.4e-05"), std::string::npos)
      << table;
  EXPECT_NE(table.find("8.4e-05   diverged   -               no      step"), std::string::npos)
      << table;
  EXPECT_NE(table.find("|max_abs_e_tail - reference| <= 0.001"), std::string::npos) << table;
}

TEST(StabilityClient, TheFigureHasLogAxesAndMarksTheDivergedRuns) {
  const std::string script = StabilityScript(Answer(), {"png", "svg"});
  EXPECT_NE(script.find("set logscale xy"), std::string::npos);
  // Paths relative to the script's directory: `gnuplot stability.gp` there redraws it.
  EXPECT_NE(script.find("plot 'stability_proposed_dt.dat' using 1:2"), std::string::npos)
      << script;
  EXPECT_NE(script.find("($3 > 0 ? "), std::string::npos);  // diverged: crosses at the top
  EXPECT_NE(script.find("set output 'stability.png'"), std::string::npos) << script;
  EXPECT_NE(script.find("set output 'stability.svg'"), std::string::npos) << script;
  // --formats svg: the SVG alone.
  const std::string svg = StabilityScript(Answer(), {"svg"});
  EXPECT_EQ(svg.find("stability.png"), std::string::npos) << svg;
  EXPECT_NE(svg.find("set output 'stability.svg'"), std::string::npos) << svg;
  // No control-period study in the answer: no second panel's data file, and no empty half.
  EXPECT_EQ(script.find("stability_proposed_control_period.dat"), std::string::npos);
  EXPECT_NE(script.find("set multiplot layout 1,1 "), std::string::npos) << script;
  // Labels as they are (no subscripts), the step's unit, proposed in its colour of every figure.
  EXPECT_NE(script.find("noenhanced"), std::string::npos);
  EXPECT_NE(script.find("set xlabel 'dt [s]'"), std::string::npos);
  EXPECT_NE(script.find(absl::StrCat("lc rgb '", StyleOf("proposed").color, "'")),
            std::string::npos);
  // PDF and the LaTeX form too, at the width asked.
  const std::string paper = StabilityScript(Answer(), {"pdf", "tex"}, 3.5);
  EXPECT_NE(paper.find("set terminal pdfcairo size 3.5in"), std::string::npos) << paper;
  EXPECT_NE(paper.find("set output 'tex/stability.tex'"), std::string::npos) << paper;
  EXPECT_NE(paper.find("max\\_abs\\_e\\_tail"), std::string::npos) << "escaped for LaTeX";
}

}  // namespace
}  // namespace armbench::client
