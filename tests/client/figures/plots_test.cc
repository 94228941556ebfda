#include "client/figures/plots.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "sim/palette.h"
#include "controllers/registry.h"
#include "tests/client/figures/figure_files.h"

namespace armbench::client {
namespace {

using sim::kReferenceColor;
using sim::LawStyle;
using sim::LawStyles;
using sim::StyleOf;

namespace fs = std::filesystem;
using figure_test::Image;
using figure_test::ReadPng;
using figure_test::ReadText;

// A series as client/figures/run_figures.cc builds it from a RunHeader: the loop's signals for m = 2 (the order of
// sim/signals.h), then `own` (the controller's). Its CSV is `dir`/`label`/trajectory.csv.
PlotSeries Series(const std::string& dir, const std::string& label,
                  const std::string& position_unit, const std::vector<PlotSignal>& own) {
  PlotSeries s;
  s.label = label;
  s.csv_path = (fs::path(dir) / label / "trajectory.csv").string();
  s.end_time = 1.0;
  const std::string input_unit = position_unit.empty() ? "" : "N·m";
  const std::string velocity_unit = position_unit.empty() ? "1/s" : position_unit + "/s";
  std::vector<PlotSignal> signals = {{"t", "s", 1, false, false},
                                     {"q", position_unit, 2, true, false},
                                     {"dq", velocity_unit, 2, true, false},
                                     {"q_ref", position_unit, 2, true, false},
                                     {"e", position_unit, 2, true, false},
                                     {"u", input_unit, 2, true, false},
                                     {"u_a", input_unit, 2, true, false},
                                     {"rho", "", 2, true, false},
                                     {"u_min", input_unit, 2, true, false},
                                     {"u_max", input_unit, 2, true, false},
                                     {"u_a_min", input_unit, 2, true, false},
                                     {"u_a_max", input_unit, 2, true, false}};
  signals.insert(signals.end(), own.begin(), own.end());
  for (const PlotSignal& signal : signals) {
    s.signals.push_back(signal);
    if (!signal.per_joint) {
      s.columns.push_back(signal.name);
    } else {
      for (int i = 1; i <= signal.width; ++i) s.columns.push_back(signal.name + std::to_string(i));
    }
  }
  return s;
}

const std::vector<PlotSignal> kProposedStates = {{"s", "rad/s", 2, true, true},
                                                 {"zeta", "", 1, false, true},
                                                 {"theta_hat", "", 1, false, true},
                                                 {"hbar", "", 1, false, true}};

// Writes a series' CSV: rows of value(t, column) at t = 0, dt, …, (rows−1)·dt.
void WriteCsv(const std::string& path, const PlotSeries& s, int rows, double dt,
              const std::function<std::string(double, const std::string&)>& value) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path);
  out << absl::StrJoin(s.columns, ",") << "\n";
  for (int k = 0; k < rows; ++k) {
    const double t = k * dt;
    std::vector<std::string> fields = {absl::StrCat(t)};
    for (std::size_t c = 1; c < s.columns.size(); ++c) fields.push_back(value(t, s.columns[c]));
    out << absl::StrJoin(fields, ",") << "\n";
  }
}

// The y ranges the script sets, in order ("set yrange [lo:hi]").
std::vector<std::pair<double, double>> YRanges(const std::string& script) {
  std::vector<std::pair<double, double>> out;
  const std::regex range(R"(set yrange \[([^:\]]+):([^\]]+)\])");
  for (auto it = std::sregex_iterator(script.begin(), script.end(), range);
       it != std::sregex_iterator(); ++it) {
    out.emplace_back(std::stod((*it)[1].str()), std::stod((*it)[2].str()));
  }
  return out;
}

// The script of figure `stem` (plot/STEM.gp).
std::string ScriptOf(const FigureSet& set, const std::string& stem) {
  for (const auto& [name, script] : FigureScripts(set)) {
    if (name == "plot/" + stem + ".gp") return script;
  }
  return "";
}

class PlotsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           absl::StrCat("armbench_plots_", info->name(), "_", ::getpid());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  FigureSet Set() {
    FigureSet set;
    set.out_dir = (dir_ / "out").string();
    set.title = "paper-arm3, faults.polarity=negative";
    set.dof = 2;
    return set;
  }
  fs::path dir_;
};

TEST_F(PlotsTest, ThePapersPanelsAndEveryDeclaredStateGetAFigureLabelledWithItsSymbolAndUnit) {
  FigureSet set = Set();
  set.formats = {"png", "tex"};
  set.series.push_back(Series(set.out_dir, "proposed", "rad", kProposedStates));
  set.series.push_back(Series(set.out_dir, "pd", "rad", {}));
  set.series.push_back(Series(set.out_dir, "custom", "rad", {{"w_x", "N·m", 1, false, true}}));
  for (const PlotSeries& s : set.series) {
    WriteCsv(s.csv_path, s, 3, 0.01, [](double, const std::string&) { return std::string("1"); });
  }
  EXPECT_EQ(FigureStems(set),
            (std::vector<std::string>{"joint_positions", "tracking_error", "control_input",
                                      "actuator_output", "error_norm", "actuator_effectiveness",
                                      "s", "adaptive_states"}));
  std::string g;
  for (const auto& [name, script] : FigureScripts(set)) g += script;
  // The paper's symbols, subscripted by joint, with the units the headers give; in LaTeX for tex.
  for (const char* label : {"'q_{1} [rad]'", "'e_{1} [rad]'", "'u_{2} [N·m]'", "'u_{a,2} [N·m]'",
                            "'ρ_{1}'", "'s_{2} [rad/s]'", "'ζ'", "'θ̂'", "'ħ(ζ)'",
                            "'w\\_x [N·m]'", "'$q_{1}$ [rad]'", "'$u_{a,2}$ [N$\\cdot$m]'",
                            "'$\\hat{\\theta}$'", "'$\\hbar(\\zeta)$'", "'\\texttt{w\\_x} [N$\\cdot$m]'"}) {
    EXPECT_NE(g.find(absl::StrCat("set ylabel ", label)), std::string::npos) << label;
  }
  EXPECT_NE(g.find("controller states: ζ, θ̂, ħ(ζ), w_x"), std::string::npos);
  // Each figure draws from its own data file, named relative to the output directory.
  EXPECT_NE(g.find("plot 'plot/joint_positions_600dpi.dat' index 0 "), std::string::npos) << g;
  EXPECT_NE(g.find("'plot/joint_positions_72dpi.dat' index 0 "), std::string::npos);
  EXPECT_EQ(g.find(set.out_dir), std::string::npos) << "no absolute path";
}

TEST_F(PlotsTest, ADimensionlessPlantGetsNoUnitsAndALawWithoutStatesNoStateFigure) {
  FigureSet set = Set();
  set.series.push_back(Series(set.out_dir, "pd", "", {}));
  EXPECT_EQ(FigureStems(set),
            (std::vector<std::string>{"joint_positions", "tracking_error", "control_input",
                                      "actuator_output", "error_norm", "actuator_effectiveness"}));
  std::string g;
  for (const auto& [name, script] : FigureScripts(set)) g += script;
  EXPECT_NE(g.find("set ylabel 'e_{1}'"), std::string::npos) << g;
  EXPECT_NE(g.find("set ylabel 'q_{2}'"), std::string::npos) << g;
  EXPECT_EQ(g.find("[rad"), std::string::npos);
  EXPECT_EQ(g.find("N·m"), std::string::npos);
}

TEST_F(PlotsTest, SizesAndBoundsOfTheFigureFlagsAreCheckedNamingTheFlag) {
  EXPECT_DOUBLE_EQ(ParseFigureSize("column", "--figure-size")->width_in, 3.5);
  EXPECT_DOUBLE_EQ(ParseFigureSize("page", "--figure-size")->width_in, 7.16);
  const auto custom = ParseFigureSize("5x3", "--figure-size");
  ASSERT_TRUE(custom.ok());
  EXPECT_DOUBLE_EQ(custom->width_in, 5);
  EXPECT_DOUBLE_EQ(custom->height_in, 3);
  EXPECT_EQ(ParseFigureSize("wide", "--figure-size").status().message(),
            "--figure-size: must be column, page or WxH in inches (e.g. 5x3), got 'wide'");
  EXPECT_EQ(ParseFigureSize("0.5x3", "--figure-size").status().message(),
            "--figure-size: W must be in [1.5, 40] inches, got 0.5");
  EXPECT_EQ(ParseFigureSize("5x100", "--figure-size").status().message(),
            "--figure-size: H must be in [1.5, 40] inches, got 100");
  const auto window = ParseTimeWindow("0.5, 2", "--window");
  ASSERT_TRUE(window.ok());
  EXPECT_EQ(*window, std::make_pair(0.5, 2.0));
  EXPECT_EQ(ParseTimeWindow("2", "--window").status().message(),
            "--window: must be T0,T1 in seconds (e.g. 0,0.5), got '2'");
  EXPECT_EQ(ParseTimeWindow("-1,2", "--window").status().message(),
            "--window: T0 must be >= 0, got -1");
  EXPECT_EQ(ParseTimeWindow("2,1", "--window").status().message(),
            "--window: T1 must be > T0 = 2, got 1");
  EXPECT_EQ(ParseTimeWindow("0,nan", "--window").status().message(),
            "--window: must be T0,T1 in seconds (e.g. 0,0.5), got '0,nan'");
}

TEST_F(PlotsTest, FormatsAreChosenAndAnUnknownOneIsRefusedNamingTheFlag) {
  EXPECT_EQ(*ParseFigureFormats("png,svg", "--formats"), (std::vector<std::string>{"png", "svg"}));
  EXPECT_EQ(*ParseFigureFormats(" svg ,SVG,pdf,tex", "--formats"),
            (std::vector<std::string>{"svg", "pdf", "tex"}));
  const auto eps = ParseFigureFormats("png,eps", "--formats");
  ASSERT_FALSE(eps.ok());
  EXPECT_EQ(eps.status().message(),
            "--formats: unknown figure format 'eps' (known: png, svg, pdf, tex)");
  const auto none = ParseFigureFormats(",", "--formats");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().message(), "--formats: give at least one of png, svg, pdf, tex");
}

// Every law of the registry has its own colour and its own dash, so that the laws stay apart in
// greyscale too; no law is drawn in the reference's black.
TEST(PaletteTest, EveryRegisteredLawHasADistinctStyle) {
  std::set<std::string> colors, dashes;
  for (const controllers::ControllerRow& row : controllers::Controllers()) {
    const auto& styles = LawStyles();
    const bool listed = std::any_of(styles.begin(), styles.end(),
                                    [&](const LawStyle& s) { return s.law == row.name; });
    EXPECT_TRUE(listed) << row.name << " has no style in sim/palette.cc";
    const LawStyle style = StyleOf(row.name);
    EXPECT_TRUE(colors.insert(std::string(style.color)).second) << row.name << ": colour taken";
    EXPECT_TRUE(dashes.insert(std::string(style.dash)).second) << row.name << ": dash taken";
    EXPECT_NE(style.color, kReferenceColor) << row.name;
  }
  EXPECT_EQ(LawStyles().size(), controllers::Controllers().size()) << "a style of no law";
  // A second run of a law (a variant) keeps the colour, not the dash.
  EXPECT_EQ(StyleOf("proposed", 1).color, StyleOf("proposed").color);
  EXPECT_NE(StyleOf("proposed", 1).dash, StyleOf("proposed").dash);
}

// Writes the CSVs of `set`'s series: a smooth response, u chattering at the step rate with its
// band, over `rows` samples of 1 ms.
void WriteRealisticCsvs(const FigureSet& set, int rows) {
  for (std::size_t k = 0; k < set.series.size(); ++k) {
    const double phase = static_cast<double>(k);
    WriteCsv(set.series[k].csv_path, set.series[k], rows, 1e-3,
             [&](double t, const std::string& c) {
               const double smooth = std::sin(0.7 * t + phase) * std::exp(-0.1 * t);
               const double chatter = (static_cast<long>(t * 1e3) % 2 ? 0.3 : -0.3) * (1 + phase);
               if (c.rfind("u_min", 0) == 0 || c.rfind("u_a_min", 0) == 0) {
                 return absl::StrCat(smooth - std::abs(chatter));
               }
               if (c.rfind("u_max", 0) == 0 || c.rfind("u_a_max", 0) == 0) {
                 return absl::StrCat(smooth + std::abs(chatter));
               }
               if (c[0] == 'u') return absl::StrCat(smooth + chatter);
               if (c.rfind("rho", 0) == 0) return std::string(t < 5 ? "1" : "0.4");
               if (c.rfind("q_ref", 0) == 0) return absl::StrCat(std::sin(0.7 * t));
               return absl::StrCat(smooth + 1e-3 * std::sin(40 * t + phase));
             });
  }
}

// Redraws every figure of `set` with solid lines: a dash
// pattern's phase follows the path's vertices (gnuplot's cairo terminals stroke a long path in
// pieces, each restarting the pattern), so dashes do not fall at the same places in a drawing of
// 4 samples a column and one of 20. The reduction keeps each column's pixels, not its vertices.
void RedrawSolid(const FigureSet& set) {
  const std::regex dash(R"(dt \([0-9.,]+\))");
  for (const std::string& stem : FigureStems(set)) {
    const fs::path path = fs::path(set.out_dir) / "plot" / (stem + ".gp");
    std::string script = std::regex_replace(ReadText(path), dash, "dt solid");
    {
      std::ofstream out(path, std::ios::trunc);
      out << script;
      ASSERT_TRUE(out.good()) << path;
    }
    ASSERT_EQ(ReadText(path).find("dt ("), std::string::npos) << path;
    const std::string command = absl::StrCat("cd '", set.out_dir, "' && '", FindGnuplot(),
                                             "' plot/", stem, ".gp > /dev/null 2>&1");
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
  }
}

// The pixels of `a` and `b` whose colour differs by more than `tolerance` (of 255) in a channel.
std::size_t PixelsDiffering(const Image& a, const Image& b, int tolerance) {
  std::size_t differ = 0;
  for (std::size_t i = 0; i + 2 < a.rgb.size(); i += 3) {
    bool d = false;
    for (std::size_t c = 0; c < 3; ++c) d = d || std::abs(a.rgb[i + c] - b.rgb[i + c]) > tolerance;
    differ += d;
  }
  return differ;
}

// The point of the M4 reduction: a figure drawn from it is the figure drawn from every sample.
// Each PNG of a 20,000-sample comparison (u chattering at the step rate with its bands, smooth q
// and e with a ripple, a step in rho) is drawn from both, and at most 0.1% of its pixels differ
// by more than 1/16 of full scale in a channel (antialiasing: cairo's coverage of a line drawn
// as 20 short segments and as 2 long ones differs in its last bits).
TEST_F(PlotsTest, TheReductionDrawsThePixelsOfEverySample) {
  if (FindGnuplot().empty()) GTEST_SKIP() << "no gnuplot";
  FigureSet set = Set();
  set.formats = {"png"};
  set.fault_time = 5;
  set.series.push_back(Series(set.out_dir, "proposed", "rad", {}));
  set.series.back().law = "proposed";
  set.series.push_back(Series(set.out_dir, "other", "rad", {}));  // no law: grey, solid
  for (PlotSeries& s : set.series) s.end_time = 20;
  WriteRealisticCsvs(set, 20000);
  FigureSet full = set;
  full.out_dir = (dir_ / "full").string();
  full.reduce = false;
  ASSERT_TRUE(WriteFigures(set).ok());
  ASSERT_TRUE(WriteFigures(full).ok());
  for (const std::string& stem : FigureStems(set)) {
    // And it is a reduction: the data gnuplot reads is a fraction of the samples.
    const auto reduced_size = fs::file_size(fs::path(set.out_dir) / "plot" / (stem + "_600dpi.dat"));
    const auto full_size = fs::file_size(fs::path(full.out_dir) / "plot" / (stem + "_600dpi.dat"));
    EXPECT_LT(reduced_size * 2, full_size) << stem;
  }
  {
    const int tolerance = 16;
    RedrawSolid(set);
    RedrawSolid(full);
    for (const std::string& stem : FigureStems(set)) {
      const Image reduced = ReadPng(fs::path(set.out_dir) / (stem + ".png"));
      const Image all = ReadPng(fs::path(full.out_dir) / (stem + ".png"));
      ASSERT_GT(reduced.width, 0) << stem;
      ASSERT_EQ(reduced.width, all.width) << stem;
      ASSERT_EQ(reduced.height, all.height) << stem;
      const std::size_t differ = PixelsDiffering(reduced, all, tolerance);
      const double pixels = static_cast<double>(all.rgb.size() / 3);
      EXPECT_LE(static_cast<double>(differ), 0.001 * pixels)
          << stem << ": " << differ << " of " << pixels << " pixels differ";
      std::printf("%s: %zu of %.0f pixels differ\n", stem.c_str(), differ, pixels);
    }
  }
}

// The pictures' properties: the size of each format (IEEE's column and page widths), every law's
// colour in the legend band and in the data, the same colour for a law wherever it is listed,
// an SVG under 300 KB for 20,000 samples, the LaTeX form's labels.
TEST_F(PlotsTest, EachFormatHasItsSizeAndEachLawItsColourWhereverItIsListed) {
  if (FindGnuplot().empty()) GTEST_SKIP() << "no gnuplot";
  FigureSet set = Set();
  set.formats = {"png", "svg", "pdf", "tex"};
  set.fault_time = 5;
  for (const char* law : {"song_huang", "proposed_known", "proposed"}) {  // not the registry's order
    set.series.push_back(Series(set.out_dir, law, "rad", {}));
    set.series.back().law = law;
    set.series.back().end_time = 20;
  }
  WriteRealisticCsvs(set, 20000);
  auto written = WriteFigures(set);
  ASSERT_TRUE(written.ok()) << written.status();
  ASSERT_TRUE(written->failures.empty()) << absl::StrJoin(written->failures, "\n");
  const fs::path out(set.out_dir);
  const Image png = ReadPng(out / "tracking_error.png");
  EXPECT_EQ(png.width, 1074) << "7.16 in at 150 dpi";
  const int legend_band = png.height / 6;  // title and legend: above the first panel
  for (const char* law : {"proposed", "proposed_known", "song_huang"}) {
    const std::string color(StyleOf(law).color);
    EXPECT_GT(png.Count(color, 0, legend_band), 8) << law << " " << color << " in the legend";
    EXPECT_GT(png.Count(color, legend_band), 500) << law << " " << color << " in the panels";
  }
  EXPECT_GT(ReadPng(out / "joint_positions.png").Count(std::string(kReferenceColor), legend_band),
            200) << "q_d drawn";
  for (const std::string& stem : FigureStems(set)) {
    const std::string svg = ReadText(out / (stem + ".svg"));
    EXPECT_NE(svg.find("<svg"), std::string::npos) << stem;
    EXPECT_LE(svg.size(), 300u * 1024) << stem << ".svg";
    EXPECT_EQ(ReadText(out / (stem + ".pdf")).rfind("%PDF", 0), 0u) << stem;
    EXPECT_TRUE(fs::exists(out / "tex" / (stem + ".pdf"))) << stem;
  }
  const std::string tex = ReadText(out / "tex" / "joint_positions.tex");
  EXPECT_NE(tex.find("\\begin{picture}"), std::string::npos);
  EXPECT_NE(tex.find("$q_{1}$ [rad]"), std::string::npos);
  EXPECT_NE(tex.find("proposed\\_known"), std::string::npos) << "legend entries escaped";
  // A column-wide figure.
  set.size = {3.5, 0};
  set.formats = {"png"};
  ASSERT_TRUE(WriteFigures(set).ok());
  EXPECT_EQ(ReadPng(out / "tracking_error.png").width, 525) << "3.5 in at 150 dpi";
}

// One run completes with |u| ≤ 1; one diverges after two samples (one of them NaN) and its
// full-rate tail blows up to 1e12 and inf. Every figure is drawn; the u panels' scale is the
// completed run's, widened to show the blow-up leaving the panel, not flattened by it; the run
// diverged within 1% of the horizon, so it gets the divergence figure, scaled by the blow-up.
TEST_F(PlotsTest, ADivergedRunWithFewAndNonFiniteSamplesIsDrawnInEveryPanel) {
  if (FindGnuplot().empty()) GTEST_SKIP() << "no gnuplot";
  FigureSet set = Set();
  set.fault_time = 0.5;
  set.duration = 2;
  PlotSeries completed = Series(set.out_dir, "proposed_known", "rad", {});
  completed.law = "proposed_known";
  PlotSeries diverged = Series(set.out_dir, "proposed", "rad", kProposedStates);
  diverged.law = "proposed";
  diverged.end_time = 0.011;
  diverged.diverged = true;
  diverged.tail_csv_path = (fs::path(set.out_dir) / "proposed" / "divergence_tail.csv").string();
  WriteCsv(completed.csv_path, completed, 101, 0.01, [](double t, const std::string& c) {
    if (c.rfind("rho", 0) == 0) return std::string(t < 0.5 ? "1" : "0.4");
    return absl::StrCat(std::sin(10 * t + static_cast<double>(c.size())));
  });
  WriteCsv(diverged.csv_path, diverged, 2, 0.01, [](double t, const std::string& c) {
    return t > 0 && c == "u1" ? std::string("nan") : absl::StrCat(0.5 * std::cos(t));
  });
  WriteCsv(diverged.tail_csv_path, diverged, 1000, 1e-6, [](double t, const std::string& c) {
    if (c == "u1" && t > 9e-4) return std::string("inf");
    return absl::StrCat(std::exp(27.6 * t / 1e-3));  // up to 1e12
  });
  set.series = {completed, diverged};
  EXPECT_EQ(FigureStems(set).back(), "divergence");
  auto written = WriteFigures(set);
  ASSERT_TRUE(written.ok()) << written.status();
  EXPECT_TRUE(written->failures.empty()) << absl::StrJoin(written->failures, "\n");
  for (const std::string& stem : FigureStems(set)) {
    for (const char* ext : {".png", ".svg"}) {
      const fs::path figure = fs::path(set.out_dir) / (stem + ext);
      EXPECT_TRUE(fs::exists(figure) && fs::file_size(figure) > 1000) << figure;
    }
    // The two samples of the diverged run get a point each; its full-rate tail of 1,000 is a
    // line (a marker each made paper-mimo2-reversed's divergence.svg 376 KB).
    const std::string svg = ReadText(fs::path(set.out_dir) / (stem + ".svg"));
    std::size_t markers = 0;
    for (std::size_t at = svg.find("<use xlink:href='#gpPt"); at != std::string::npos;
         at = svg.find("<use xlink:href='#gpPt", at + 1)) {
      ++markers;
    }
    EXPECT_LT(markers, 60u) << stem;
    EXPECT_LE(svg.size(), 300u * 1024) << stem;
  }
  // The u_1 panel (the first panel of control_input): the completed run spans [-1, 1], the
  // blow-up widens it by at most 3 spans each way, so it is seen leaving the panel.
  const auto ranges = YRanges(ScriptOf(set, "control_input"));
  ASSERT_FALSE(ranges.empty());
  const auto [lo, hi] = ranges.front();
  EXPECT_LT(lo, -0.9);
  EXPECT_GT(hi, 2.5) << "the diverged run's tail widens the scale";
  EXPECT_LT(hi, 10.0) << "but does not flatten the completed run";
  // The divergence figure: its own time span around the blow-up, ‖e‖ up to the tail's 1e12.
  const std::string divergence = ScriptOf(set, "divergence");
  EXPECT_NE(divergence.find("set xrange [0:0.01375]"), std::string::npos) << divergence;
  const auto blow_up = YRanges(divergence);
  ASSERT_FALSE(blow_up.empty());
  EXPECT_GT(blow_up.front().second, 1e12);
  // And the overview shows it: error_norm's inset over the upper right of its panel draws the
  // diverged run's ‖e‖ over its first 0.014 s. On the 2 s axis alone the run is drawn in the
  // first 1% of the width: its colour right of the middle (below the legend) is the inset's.
  const Image norm = ReadPng(fs::path(set.out_dir) / "error_norm.png");
  ASSERT_GT(norm.width, 0);
  const std::string blue(StyleOf("proposed").color);
  const int below_legend = norm.height / 4;
  EXPECT_GT(norm.Count(blue, below_legend, -1, norm.width / 2), 150) << "the inset's curve";
  EXPECT_GT(norm.Count(std::string(StyleOf("proposed_known").color), below_legend, -1,
                       norm.width / 2),
            150)
      << "the completed run, in the inset and in the panel";
}

// No divergence within 1% of the horizon: no inset (and no divergence figure). The error_norm
// panel is the standard height.
TEST_F(PlotsTest, ALateDivergenceGetsNoInset) {
  FigureSet set = Set();
  set.duration = 2;
  PlotSeries late = Series(set.out_dir, "proposed", "rad", {});
  late.end_time = 1.5;
  late.diverged = true;
  WriteCsv(late.csv_path, late, 151, 0.01, [](double t, const std::string&) { return absl::StrCat(t); });
  set.series = {late};
  EXPECT_EQ(FigureStems(set).back(), "actuator_effectiveness");
  EXPECT_EQ(ScriptOf(set, "error_norm").find("set object 1"), std::string::npos);
}

// ħ(ζ) stays near 1.05 and, in the diverged run's tail, turns negative and blows up to −1e4:
// the hbar panel shows the sign change (its range takes in 0) and the blow-up leaving it, not a
// curve that leaves the panel at 0.9 still positive.
TEST_F(PlotsTest, ASignChangeInTheBlowUpIsNotClippedAway) {
  FigureSet set = Set();
  PlotSeries diverged = Series(set.out_dir, "proposed", "rad", kProposedStates);
  diverged.end_time = 1.0;
  diverged.diverged = true;
  diverged.tail_csv_path = (fs::path(set.out_dir) / "proposed" / "divergence_tail.csv").string();
  WriteCsv(diverged.csv_path, diverged, 100, 0.01, [](double t, const std::string& c) {
    return c == "hbar" ? absl::StrCat(1.0 + 0.1 * t) : std::string("0.5");
  });
  WriteCsv(diverged.tail_csv_path, diverged, 10, 1e-3, [](double t, const std::string& c) {
    return c == "hbar" ? absl::StrCat(1.1 - 1e7 * t * t * t) : std::string("0.5");
  });
  set.series = {diverged};
  const auto ranges = YRanges(ScriptOf(set, "adaptive_states"));
  ASSERT_GE(ranges.size(), 3u);
  const auto [lo, hi] = ranges[2];  // zeta, theta_hat, hbar
  EXPECT_LT(lo, -0.5) << "the crossing of 0 and some of the negative side are drawn";
  EXPECT_GT(lo, -10.0) << "the blow-up to -1e4 leaves the panel instead of flattening it";
  EXPECT_GT(hi, 1.09);
  EXPECT_LT(hi, 1.5);
}

// proposed declares ζ, θ̂ and ħ; song_huang only θ̂. The figure's one legend, above its panels,
// names both.
TEST_F(PlotsTest, EveryRunDrawnInAFigureIsNamedInItsLegend) {
  FigureSet set = Set();
  set.series.push_back(Series(set.out_dir, "proposed", "rad", kProposedStates));
  set.series.push_back(
      Series(set.out_dir, "song_huang", "rad", {{"theta_hat", "", 1, false, true}}));
  for (const PlotSeries& s : set.series) {
    WriteCsv(s.csv_path, s, 3, 0.01, [](double, const std::string&) { return std::string("1"); });
  }
  const std::string figure = ScriptOf(set, "adaptive_states");
  EXPECT_NE(figure.find("title 'proposed'"), std::string::npos) << figure;
  EXPECT_NE(figure.find("title 'song_huang'"), std::string::npos) << figure;
}

// --window draws a time window alone, scaled to what happens in it.
TEST_F(PlotsTest, AWindowDrawsItsTimeSpanScaledToIt) {
  FigureSet set = Set();
  set.window = std::make_pair(0.5, 0.75);
  PlotSeries s = Series(set.out_dir, "pd", "rad", {});
  s.end_time = 1;
  WriteCsv(s.csv_path, s, 101, 0.01, [](double t, const std::string&) {
    return absl::StrCat(t < 0.5 ? 100.0 : t);  // large before the window, t inside it
  });
  set.series = {s};
  const std::string g = ScriptOf(set, "tracking_error");
  EXPECT_NE(g.find("set xrange [0.5:0.75]"), std::string::npos) << g;
  const auto ranges = YRanges(g);
  ASSERT_FALSE(ranges.empty());
  EXPECT_LT(ranges.front().second, 1.0) << "the values before the window do not scale it";
}

// A run that diverged at its first sample, alone: no completed run to set the scale.
TEST_F(PlotsTest, ARunWithOneSampleAloneIsStillDrawn) {
  if (FindGnuplot().empty()) GTEST_SKIP() << "no gnuplot";
  FigureSet set = Set();
  set.formats = {"png"};
  PlotSeries s = Series(set.out_dir, "proposed", "rad", kProposedStates);
  s.end_time = 1e-5;
  s.diverged = true;
  WriteCsv(s.csv_path, s, 1, 1e-5, [](double, const std::string& c) {
    return c == "zeta" ? std::string("nan") : std::string("0.25");
  });
  set.series = {s};
  auto written = WriteFigures(set);
  ASSERT_TRUE(written.ok()) << written.status();
  EXPECT_TRUE(written->failures.empty()) << absl::StrJoin(written->failures, "\n");
  EXPECT_EQ(written->files.size(), FigureStems(set).size());
  for (const std::string& f : written->files) EXPECT_GT(fs::file_size(f), 1000u) << f;
  EXPECT_FALSE(fs::exists(fs::path(set.out_dir) / "tracking_error.svg")) << "png only";
}

// plot.gp redraws every figure and plot/STEM.gp its own, from inside the output directory.
TEST_F(PlotsTest, EveryFigureRedrawsFromItsScriptInsideItsOutputDirectory) {
  if (FindGnuplot().empty()) GTEST_SKIP() << "no gnuplot";
  FigureSet set = Set();
  set.formats = {"png"};
  PlotSeries s = Series(set.out_dir, "pd", "rad", {});
  WriteCsv(s.csv_path, s, 50, 0.02, [](double t, const std::string&) { return absl::StrCat(t); });
  set.series = {s};
  auto written = WriteFigures(set);
  ASSERT_TRUE(written.ok()) << written.status();
  ASSERT_TRUE(written->failures.empty()) << absl::StrJoin(written->failures, "\n");
  for (const std::string& f : written->scripts) {
    EXPECT_EQ(ReadText(f).find(dir_.string()), std::string::npos) << "no absolute path: " << f;
  }
  const auto redraw = [&](const std::string& script) {
    for (const std::string& f : written->files) fs::remove(f);
    const std::string command = absl::StrCat("cd '", set.out_dir, "' && '", FindGnuplot(), "' ",
                                             script, " > /dev/null 2>&1");
    return std::system(command.c_str());
  };
  ASSERT_EQ(redraw("plot.gp"), 0);
  for (const std::string& stem : FigureStems(set)) {
    const fs::path figure = fs::path(set.out_dir) / (stem + ".png");
    EXPECT_TRUE(fs::exists(figure) && fs::file_size(figure) > 1000) << figure;
  }
  ASSERT_EQ(redraw("plot/error_norm.gp"), 0);
  EXPECT_TRUE(fs::exists(fs::path(set.out_dir) / "error_norm.png"));
  EXPECT_FALSE(fs::exists(fs::path(set.out_dir) / "tracking_error.png"));
}

TEST_F(PlotsTest, AGnuplotFailureNamesTheFigureAndTheReasonAndTheOthersAreDrawn) {
  if (FindGnuplot().empty()) GTEST_SKIP() << "no gnuplot";
  FigureSet set = Set();
  set.formats = {"png"};
  PlotSeries s = Series(set.out_dir, "pd", "rad", {});
  WriteCsv(s.csv_path, s, 50, 0.02, [](double t, const std::string&) { return absl::StrCat(t); });
  set.series = {s};
  // control_input.png cannot be written: a directory is in its place.
  fs::create_directories(fs::path(set.out_dir) / "control_input.png");
  auto written = WriteFigures(set);
  ASSERT_TRUE(written.ok()) << written.status();
  ASSERT_EQ(written->failures.size(), 1u) << absl::StrJoin(written->failures, "\n");
  EXPECT_EQ(written->failures[0].rfind("control_input (control_input.png): gnuplot: ", 0), 0u)
      << written->failures[0];
  EXPECT_NE(written->failures[0].find("cannot open file"), std::string::npos)
      << written->failures[0];
  // The figures before and after it are drawn; the failed one is not listed.
  for (const char* stem : {"tracking_error", "actuator_output", "error_norm"}) {
    EXPECT_TRUE(fs::exists(fs::path(set.out_dir) / (std::string(stem) + ".png"))) << stem;
  }
  for (const std::string& f : written->files) {
    EXPECT_EQ(f.find("control_input"), std::string::npos) << f;
  }
}

}  // namespace
}  // namespace armbench::client
