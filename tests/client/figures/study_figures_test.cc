// A study's figures, checked in the pictures gnuplot draws: a folder per metric, each variant in
// its law's colour (as compare draws it), the other axes' values as colours named in the legend,
// a log axis for a logspace one, titles with what every point shares.
#include "client/figures/study_figures.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include "absl/strings/str_cat.h"
#include "sim/palette.h"
#include "client/figures/plots.h"
#include "tests/client/figures/figure_files.h"

namespace armbench::client {
namespace {

using sim::StyleOf;
using sim::SequentialColor;
namespace pb = google::protobuf;

namespace fs = std::filesystem;
using figure_test::Image;
using figure_test::ReadPng;
using figure_test::ReadText;
using figure_test::SvgTexts;

v1::SweepResponse Result(std::int64_t point, const std::string& variant, v1::EndReason reason,
                         double rms_e, const std::map<std::string, std::string>& coordinates) {
  v1::SweepResponse r;
  r.set_point(point);
  r.set_variant(variant);
  r.set_key(absl::StrCat(variant, point));
  r.mutable_summary()->set_reason(reason);
  if (reason == v1::END_REASON_COMPLETED) (*r.mutable_summary()->mutable_metrics())["rms_e"] = rms_e;
  v1::MetricInfo* info = r.mutable_header()->add_metrics();
  info->set_name("rms_e");
  info->set_unit("rad");
  info->set_lower_is_better(true);
  for (const auto& [name, value] : coordinates) {
    v1::StudyCoordinate* c = r.add_coordinates();
    c->set_name(name);
    c->set_value(value);
  }
  return r;
}

class StudyFiguresTest : public figure_test::FigureFolderTest {
 protected:
  StudyFiguresTest() : FigureFolderTest("armbench_study_figures_") {}
};

// k log-spaced over 10, 100, 1000 for proposed and song_huang (whose run at k = 1000 failed), on
// paper-arm3 with options.duration=5: rms_e/rms_e_vs_k in PNG and SVG, each law in its palette
// colour, the failed run named in the legend, a log k axis (tics at the decades, none at 200), the
// title saying the preset and the override.
TEST_F(StudyFiguresTest, OneAxisDrawsEachVariantInItsLawsColourOnALogAxis) {
  v1::StudySpec spec;
  spec.set_name("k-sweep");
  spec.mutable_base()->set_preset("paper-arm3");
  spec.add_set("options.duration=5");
  v1::StudyAxis* axis = spec.add_axes();
  axis->set_name("k");
  axis->add_paths("controller.*.k");
  axis->mutable_logspace()->set_start(10);
  axis->mutable_logspace()->set_stop(1000);
  axis->mutable_logspace()->set_count(3);
  for (const char* law : {"proposed", "song_huang"}) {
    v1::StudyVariant* v = spec.add_variants();
    v->set_label(law);
    if (std::string(law) == "proposed") v->mutable_controller()->mutable_proposed();
    if (std::string(law) == "song_huang") v->mutable_controller()->mutable_song_huang();
  }
  std::vector<v1::SweepResponse> results;
  int point = 0;
  for (const char* law : {"proposed", "song_huang"}) {
    for (const char* k : {"10", "100", "1000"}) {
      const bool failed = std::string(law) == "song_huang" && std::string(k) == "1000";
      results.push_back(Result(point, law, failed ? v1::END_REASON_DIVERGED : v1::END_REASON_COMPLETED,
                               0.01 * (point + 1), {{"k", k}}));
      ++point;
    }
  }
  auto files = WriteStudyFigures(dir_.string(), spec, results, {}, {"png", "svg"});
  ASSERT_TRUE(files.ok()) << files.status();
  EXPECT_THAT(*files, ::testing::ElementsAre((dir_ / "rms_e" / "rms_e_vs_k.png").string(),
                                             (dir_ / "rms_e" / "rms_e_vs_k.svg").string()));
  const Image png = ReadPng(dir_ / "rms_e" / "rms_e_vs_k.png");
  EXPECT_EQ(png.width, 900);
  EXPECT_EQ(png.height, 560);
  for (const char* law : {"proposed", "song_huang"}) {
    EXPECT_GT(png.Count(std::string(StyleOf(law).color)), 100) << law;
  }
  const std::set<std::string> texts = SvgTexts(ReadText(dir_ / "rms_e" / "rms_e_vs_k.svg"));
  for (const char* text : {"proposed", "song_huang", "song_huang failed", "k (log scale)",
                           "rms_e [rad]", "10", "100", "1000"}) {
    EXPECT_TRUE(texts.count(text)) << text << " in " << ::testing::PrintToString(texts);
  }
  EXPECT_FALSE(texts.count("200")) << "a linear axis' tic";
  bool title = false;
  for (const std::string& t : texts) {
    title = title || (t.find("paper-arm3") != std::string::npos &&
                      t.find("options.duration=5") != std::string::npos);
  }
  EXPECT_TRUE(title) << "the title carries the base and its overrides";
  // The failed run: a × at the lowest value.
  EXPECT_NE(ReadText(dir_ / "plots" / "rms_e_vs_k.dat").find("1000 0.01"), std::string::npos);
  // plot.gp redraws every figure from inside the study's directory, into its metric's folder.
  fs::remove(dir_ / "rms_e" / "rms_e_vs_k.png");
  const std::string redraw = absl::StrCat("cd '", dir_.string(), "' && '", FindGnuplot(),
                                          "' plot.gp > /dev/null 2>&1");
  ASSERT_EQ(std::system(redraw.c_str()), 0);
  EXPECT_EQ(ReadPng(dir_ / "rms_e" / "rms_e_vs_k.png").width, 900);
}

// A 2-D grid (k × c, 2 × 2) with one failed run and a third axis of one value: against k, the
// values of c are the colours (the sequential ramp, in their order), named in the legend, and
// against c those of k; the map of the grid shows every run; the axis of one value is no
// dimension, but the titles say its value.
TEST_F(StudyFiguresTest, TheOtherAxesValuesAreTheColoursWithALegend) {
  v1::StudySpec spec;
  spec.set_name("grid");
  spec.mutable_base()->set_preset("paper-mimo2");
  spec.mutable_base()->mutable_options()->set_duration(3);
  for (const char* name : {"k", "c", "fixed"}) {
    v1::StudyAxis* axis = spec.add_axes();
    axis->set_name(name);
    axis->add_paths(absl::StrCat("x.", name));
  }
  spec.add_variants()->set_label("a");
  std::vector<v1::SweepResponse> results;
  for (int i = 0; i < 4; ++i) {
    results.push_back(Result(i, "a", i == 3 ? v1::END_REASON_DIVERGED : v1::END_REASON_COMPLETED,
                             0.25 * (i + 1),
                             {{"k", absl::StrCat(1 + i / 2)}, {"c", absl::StrCat(10 + i % 2)},
                              {"fixed", "7"}}));
  }
  auto files = WriteStudyFigures(dir_.string(), spec, results, {"rms_e"}, {"png", "svg"});
  ASSERT_TRUE(files.ok()) << files.status();
  std::vector<std::string> names;
  for (const std::string& f : *files) names.push_back(fs::relative(f, dir_).string());
  EXPECT_THAT(names, ::testing::UnorderedElementsAre(
                         "rms_e/rms_e_vs_k.png", "rms_e/rms_e_vs_c.png", "rms_e/heatmap_rms_e_a.png",
                         "rms_e/rms_e_vs_k.svg", "rms_e/rms_e_vs_c.svg", "rms_e/heatmap_rms_e_a.svg"));
  for (const auto& [against, other] : {std::pair{"k", "c"}, {"c", "k"}}) {
    const fs::path stem = dir_ / "rms_e" / absl::StrCat("rms_e_vs_", against);
    const Image png = ReadPng(stem.string() + ".png");
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_GT(png.Count(SequentialColor(i, 2)), 50) << against << ": colour " << i;
    }
    const std::set<std::string> texts = SvgTexts(ReadText(stem.string() + ".svg"));
    const std::vector<std::string> legend =
        std::string(other) == "c" ? std::vector<std::string>{"c=10", "c=11", "c=11 failed"}
                                  : std::vector<std::string>{"k=1", "k=2", "k=2 failed"};
    for (const std::string& entry : legend) {
      EXPECT_TRUE(texts.count(entry)) << entry << " in " << ::testing::PrintToString(texts);
    }
    bool title = false;
    for (const std::string& t : texts) {
      title = title || (t.find("paper-mimo2") != std::string::npos &&
                        t.find("options.duration=3") != std::string::npos &&
                        t.find("fixed=7") != std::string::npos);
    }
    EXPECT_TRUE(title) << against << ": the base, its override and the constant axis";
  }
  EXPECT_EQ(ReadText(dir_ / "plots" / "heatmap_rms_e_a.dat"),
            "1 10 0.25\n1 11 0.5\n2 10 0.75\n\n\n2 11\n");
  EXPECT_GT(ReadPng(dir_ / "rms_e" / "heatmap_rms_e_a.png").width, 0);
}

// A Monte Carlo study over a grid axis (polarity: positive, negative): an ECDF per variant and
// grid point, in the variant's law's colour, never a mixture of both directions; a grid point
// whose runs all failed has no curve but a legend entry that says so.
TEST_F(StudyFiguresTest, EcdfsArePerGridPointAndAGroupThatAllFailedIsNamed) {
  v1::StudySpec spec;
  spec.set_name("mc");
  spec.mutable_base()->set_preset("paper-mimo2");
  v1::StudyAxis* axis = spec.add_axes();
  axis->set_name("polarity");
  axis->add_paths("faults.polarity");
  spec.mutable_monte_carlo()->set_samples(2);
  v1::StudyVariant* variant = spec.add_variants();
  variant->set_label("a");
  variant->mutable_controller()->mutable_proposed();
  std::vector<v1::SweepResponse> results;
  for (int i = 0; i < 4; ++i) {
    const bool negative = i >= 2;
    results.push_back(Result(i, "a", negative ? v1::END_REASON_DIVERGED : v1::END_REASON_COMPLETED,
                             0.25 * (i + 1), {{"polarity", negative ? "negative" : "positive"}}));
  }
  auto files = WriteStudyFigures(dir_.string(), spec, results, {"rms_e"}, {"png", "svg"});
  ASSERT_TRUE(files.ok()) << files.status();
  ASSERT_EQ(files->size(), 2u);
  EXPECT_EQ(fs::relative((*files)[0], dir_), fs::path("rms_e") / "ecdf_rms_e.png");
  EXPECT_EQ(ReadText(dir_ / "plots" / "ecdf_rms_e.dat"), "0.25 0.5\n0.5 1\n\n\n");
  EXPECT_GT(ReadPng(dir_ / "rms_e" / "ecdf_rms_e.png").Count(std::string(StyleOf("proposed").color)),
            100);
  const std::set<std::string> texts = SvgTexts(ReadText(dir_ / "rms_e" / "ecdf_rms_e.svg"));
  for (const char* entry : {"a, polarity=positive", "a, polarity=negative (all 2 failed)"}) {
    EXPECT_TRUE(texts.count(entry)) << entry << " in " << ::testing::PrintToString(texts);
  }
}

// A fault matrix: three laws × two presets (an axis of names) × two severities, one run
// diverged: a figure per severity (rows the laws, columns the presets) with a log colour scale
// (the values span decades), the failed cell grey with a × and "diverged", and a table beside
// them with every cell.
TEST_F(StudyFiguresTest, AnAxisOfNamesDrawsAMatrixPerPanelWithATable) {
  v1::StudySpec spec;
  spec.set_name("matrix");
  spec.mutable_base()->set_preset("paper-arm3");
  v1::StudyAxis* fault = spec.add_axes();
  fault->set_name("fault");
  fault->add_paths("preset");
  fault->add_values("paper-arm3");
  fault->add_values("paper-arm3-payload");
  v1::StudyAxis* severity = spec.add_axes();
  severity->set_name("severity");
  severity->add_paths("params.severity");
  severity->add_values("0.5");
  severity->add_values("1");
  const char* const laws[] = {"proposed", "proposed_known", "song_huang"};
  for (const char* law : laws) {
    v1::StudyVariant* v = spec.add_variants();
    v->set_label(law);
    const pb::FieldDescriptor* f = v1::Controller::descriptor()->FindFieldByName(law);
    v->mutable_controller()->GetReflection()->MutableMessage(v->mutable_controller(), f);
  }
  std::vector<v1::SweepResponse> results;
  int point = 0;
  for (const char* law : laws) {
    for (const char* preset : {"paper-arm3", "paper-arm3-payload"}) {
      for (const char* s : {"0.5", "1"}) {
        const bool failed = std::string(law) == "song_huang" &&
                            std::string(preset) == "paper-arm3-payload" && std::string(s) == "1";
        results.push_back(Result(point, law,
                                 failed ? v1::END_REASON_DIVERGED : v1::END_REASON_COMPLETED,
                                 0.001 * std::pow(10.0, point % 4),
                                 {{"fault", preset}, {"severity", s}}));
        ++point;
      }
    }
  }
  auto files = WriteStudyFigures(dir_.string(), spec, results, {"rms_e"}, {"png", "svg"});
  ASSERT_TRUE(files.ok()) << files.status();
  std::vector<std::string> names;
  for (const std::string& f : *files) names.push_back(fs::relative(f, dir_).string());
  for (const char* panel : {"severity_0_5", "severity_1"}) {
    for (const char* format : {"png", "svg"}) {
      const std::string name = absl::StrCat("rms_e/matrix_rms_e_", panel, ".", format);
      EXPECT_THAT(names, ::testing::Contains(name));
    }
  }
  const std::set<std::string> texts =
      SvgTexts(ReadText(dir_ / "rms_e" / "matrix_rms_e_severity_1.svg"));
  for (const char* text : {"proposed", "proposed_known", "song_huang", "paper-arm3",
                           "paper-arm3-payload", "diverged", "rms_e [rad] (log scale)", "fault"}) {
    EXPECT_TRUE(texts.count(text)) << text << " in " << ::testing::PrintToString(texts);
  }
  bool title = false;
  for (const std::string& t : texts) title = title || t.find("at severity=1") != std::string::npos;
  EXPECT_TRUE(title) << "the panel's severity in the title";
  EXPECT_TRUE(texts.count("the run failed (its end reason in the cell)"));
  // The other panel has no failure: no cell says so, nor the legend.
  const std::set<std::string> healthy =
      SvgTexts(ReadText(dir_ / "rms_e" / "matrix_rms_e_severity_0_5.svg"));
  EXPECT_FALSE(healthy.count("diverged"));
  EXPECT_FALSE(healthy.count("the run failed (its end reason in the cell)"));
  // The failed run's cell: grey, beside the palette's cells.
  const Image png = ReadPng(dir_ / "rms_e" / "matrix_rms_e_severity_1.png");
  EXPECT_GT(png.Count("#d9d9d9"), 1000);
  EXPECT_LT(ReadPng(dir_ / "rms_e" / "matrix_rms_e_severity_0_5.png").Count("#d9d9d9"), 50);
  // The table: a row per law, a column per preset and severity, the failure by its end reason.
  EXPECT_EQ(ReadText(dir_ / "rms_e" / "matrix_rms_e.csv"),
            "variant,paper-arm3 (severity=0.5),paper-arm3-payload (severity=0.5),"
            "paper-arm3 (severity=1),paper-arm3-payload (severity=1)\n"
            "proposed,0.001,0.1,0.01,1\n"
            "proposed_known,0.001,0.1,0.01,1\n"
            "song_huang,0.001,0.1,0.01,diverged\n");
  const std::string markdown = ReadText(dir_ / "rms_e" / "matrix_rms_e.md");
  EXPECT_NE(markdown.find("| song_huang | 0.001 | 0.1 | 0.01 | diverged |"), std::string::npos)
      << markdown;
}

}  // namespace
}  // namespace armbench::client
