// The step-size study's figure, checked in the pictures gnuplot draws: their sizes and formats,
// each law's colour, a panel per study that ran (no empty half), the labels as they are with
// their units (max_abs_e_tail [rad], not max subscript abs…).
#include "client/figures/stability_figures.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "sim/palette.h"
#include "client/figures/plots.h"
#include "tests/client/figures/figure_files.h"

namespace armbench::client {
namespace {

using sim::StyleOf;

namespace fs = std::filesystem;
using figure_test::Image;
using figure_test::ReadPng;
using figure_test::ReadText;

// A study of `label`: the reference at 1e-5, passing runs up to 7e-5, a diverged one at 8.4e-5.
void AddStudy(v1::StabilityStudy* study, const char* variable, double metric) {
  study->set_variable(variable);
  study->set_reference_metric(metric);
  study->set_largest_passing(7e-5);
  study->set_smallest_failing(8.4e-5);
  for (auto [value, diverged] :
       {std::pair{1e-5, false}, {2e-5, false}, {4e-5, false}, {7e-5, false}, {8.4e-5, true}}) {
    v1::StabilityPoint* p = study->add_points();
    p->set_value(value);
    p->set_reason(diverged ? v1::END_REASON_DIVERGED : v1::END_REASON_COMPLETED);
    if (!diverged) p->set_metric(metric * (1 + value * 1e3));
    p->set_passes(!diverged);
  }
}

v1::StabilityResponse Answer(bool control_period) {
  v1::StabilityResponse r;
  r.set_metric("max_abs_e_tail");
  r.set_metric_unit("rad");
  r.set_tolerance(0.1);
  r.set_relative_tolerance(true);
  for (const auto& [label, metric] : {std::pair{"proposed", 5e-4}, {"song_huang", 2e-3}}) {
    v1::StabilityResult* result = r.add_results();
    result->set_label(label);
    AddStudy(result->mutable_dt(), "dt", metric);
    if (control_period) AddStudy(result->mutable_control_period(), "control_period", metric);
  }
  return r;
}

class StabilityFigureTest : public figure_test::FigureFolderTest {
 protected:
  StabilityFigureTest() : FigureFolderTest("armbench_stability_") {}
};

// Both studies: two panels side by side, each law in its palette colour in each; every format at
// the width asked; the labels with the metric's unit, unsubscripted.
TEST_F(StabilityFigureTest, EachStudyHasAPanelAndEachLawItsColourInEveryFormat) {
  auto files = WriteStabilityFigures(Answer(true), dir_.string(), {"png", "svg", "pdf", "tex"});
  ASSERT_TRUE(files.ok()) << files.status();
  EXPECT_EQ(files->size(), 4u);
  const Image png = ReadPng(dir_ / "stability.png");
  EXPECT_EQ(png.width, 1074) << "7.16 in at 150 dpi";
  for (const char* law : {"proposed", "song_huang"}) {
    const std::string color(StyleOf(law).color);
    EXPECT_GT(png.Count(color, 0, -1, 0, png.width / 2), 100) << law << ": the dt panel";
    EXPECT_GT(png.Count(color, 0, -1, png.width / 2), 100) << law << ": the period panel";
  }
  const std::string svg = ReadText(dir_ / "stability.svg");
  for (const char* text : {"max_abs_e_tail [rad]", "dt [s]", "control period [s]",
                           "passes within 10% of the reference", ">proposed<", ">song_huang<"}) {
    EXPECT_NE(svg.find(text), std::string::npos) << text;
  }
  EXPECT_EQ(ReadText(dir_ / "stability.pdf").rfind("%PDF", 0), 0u);
  const std::string tex = ReadText(dir_ / "tex" / "stability.tex");
  EXPECT_NE(tex.find("max\\_abs\\_e\\_tail [rad]"), std::string::npos) << "escaped for LaTeX";
  EXPECT_NE(tex.find("10\\%"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir_ / "tex" / "stability.pdf"));
  // A column-wide figure.
  ASSERT_TRUE(WriteStabilityFigures(Answer(true), dir_.string(), {"png"}, 3.5).ok());
  EXPECT_EQ(ReadPng(dir_ / "stability.png").width, 525) << "3.5 in at 150 dpi";
}

// The dt study alone (--no-control-period): one panel over the whole width, none left empty.
TEST_F(StabilityFigureTest, OneStudyFillsTheWidth) {
  auto files = WriteStabilityFigures(Answer(false), dir_.string(), {"png"});
  ASSERT_TRUE(files.ok()) << files.status();
  const Image png = ReadPng(dir_ / "stability.png");
  const std::string color(StyleOf("proposed").color);
  EXPECT_GT(png.Count(color, 0, -1, 0, png.width / 2), 100);
  EXPECT_GT(png.Count(color, 0, -1, png.width / 2), 100) << "no empty half";
  // The script redraws it from its directory, its data files named relative to it.
  const std::string script = ReadText(dir_ / "stability.gp");
  EXPECT_EQ(script.find(dir_.string()), std::string::npos) << "no absolute path";
  fs::remove(dir_ / "stability.png");
  const std::string redraw = absl::StrCat("cd '", dir_.string(), "' && '", FindGnuplot(),
                                          "' stability.gp > /dev/null 2>&1");
  ASSERT_EQ(std::system(redraw.c_str()), 0);
  EXPECT_GT(ReadPng(dir_ / "stability.png").width, 0);
}

}  // namespace
}  // namespace armbench::client
