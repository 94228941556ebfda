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

namespace armbench::client {
namespace {

namespace fs = std::filesystem;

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

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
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

TEST_F(PlotsTest, ThePapersPanelsAndEveryDeclaredStateGetAFigureLabelledWithItsUnit) {
  FigureSet set = Set();
  set.series.push_back(Series(set.out_dir, "proposed", "rad", kProposedStates));
  set.series.push_back(Series(set.out_dir, "pd", "rad", {}));
  set.series.push_back(Series(set.out_dir, "custom", "rad", {{"w", "N·m", 1, false, true}}));
  EXPECT_EQ(FigureStems(set),
            (std::vector<std::string>{"joint_positions", "tracking_error", "control_input",
                                      "actuator_output", "error_norm", "actuator_effectiveness",
                                      "s", "adaptive_states"}));
  const std::string g = GnuplotScript(set);
  EXPECT_NE(g.find("set ylabel 'q_1 [rad]'"), std::string::npos) << g;
  EXPECT_NE(g.find("set ylabel 'e_1 [rad]'"), std::string::npos);
  EXPECT_NE(g.find("set ylabel 'u_2 [N·m]'"), std::string::npos);
  EXPECT_NE(g.find("set ylabel 'u_{a,2} [N·m]'"), std::string::npos);
  EXPECT_NE(g.find("set ylabel 'ρ_1'"), std::string::npos);
  EXPECT_NE(g.find("set ylabel 's_2 [rad/s]'"), std::string::npos);
  EXPECT_NE(g.find("set ylabel 'zeta'"), std::string::npos);
  EXPECT_NE(g.find("set ylabel 'w [N·m]'"), std::string::npos);
  EXPECT_NE(g.find("set ylabel 'theta\\_hat'"), std::string::npos);  // literal, not subscript
  EXPECT_NE(g.find("controller states: zeta, theta_hat, hbar, w"), std::string::npos);
  // Paths relative to the output directory; every value through fin() (non-finite: a gap).
  // q_d (q_ref1, column 6) once, dashed, from the first run; q1 is column 2.
  EXPECT_NE(g.find("'proposed/trajectory.csv' skip 1 using 1:(fin($6)) with lines dt 2"),
            std::string::npos);
  EXPECT_NE(g.find("title 'q_d'"), std::string::npos);
  EXPECT_EQ(g.find("'pd/trajectory.csv' skip 1 using 1:(fin($6)) with lines dt 2"),
            std::string::npos);
  EXPECT_NE(g.find("'pd/trajectory.csv' skip 1 using 1:(fin($2)) with lines"), std::string::npos);
  // zeta is column 1 + 2·11 + 2 + 1 = 26 of proposed's file; pd's file has no such line.
  EXPECT_NE(g.find("'proposed/trajectory.csv' skip 1 using 1:(fin($26)) "), std::string::npos);
  // w is column 24 of custom's file (its controller declares nothing else).
  EXPECT_NE(g.find("'custom/trajectory.csv' skip 1 using 1:(fin($24)) "), std::string::npos);
  // u_2's band: u_min2 is column 17, u_max2 column 19; u_a_2's: columns 21 and 23.
  EXPECT_NE(g.find("'pd/trajectory.csv' skip 1 using 1:(fin($17)):(fin($19)) with filledcurves"),
            std::string::npos);
  EXPECT_NE(g.find("'pd/trajectory.csv' skip 1 using 1:(fin($21)):(fin($23)) with filledcurves"),
            std::string::npos);
  // ρ_2 is column 15.
  EXPECT_NE(g.find("'pd/trajectory.csv' skip 1 using 1:(fin($15)) "), std::string::npos);
  // The title says what was run, then what the figure shows.
  EXPECT_NE(g.find("title \"paper-arm3, faults.polarity=negative\\ncontrol input u per joint"),
            std::string::npos);
}

TEST_F(PlotsTest, ADimensionlessPlantGetsNoUnitsAndALawWithoutStatesNoStateFigure) {
  FigureSet set = Set();
  set.series.push_back(Series(set.out_dir, "pd", "", {}));
  EXPECT_EQ(FigureStems(set),
            (std::vector<std::string>{"joint_positions", "tracking_error", "control_input",
                                      "actuator_output", "error_norm", "actuator_effectiveness"}));
  const std::string g = GnuplotScript(set);
  EXPECT_NE(g.find("set ylabel 'e_1'"), std::string::npos) << g;
  EXPECT_NE(g.find("set ylabel 'q_2'"), std::string::npos) << g;
  EXPECT_EQ(g.find("[rad"), std::string::npos);
  EXPECT_EQ(g.find("N·m"), std::string::npos);
}

TEST_F(PlotsTest, LegendsSitOutsideTheDataAndTheFaultLineBehindThem) {
  FigureSet set = Set();
  set.fault_time = 0.5;
  set.series.push_back(Series(set.out_dir, "proposed", "rad", kProposedStates));
  const std::string g = GnuplotScript(set);
  // Every panel's data area ends at 70% of the width; the legend starts right of it.
  EXPECT_NE(g.find("set rmargin at screen 0.70\n"), std::string::npos) << g;
  EXPECT_NE(g.find("set key at screen 0.715, graph 1 left top"), std::string::npos);
  EXPECT_EQ(g.find("opaque box"), std::string::npos);
  EXPECT_EQ(g.find("top right box"), std::string::npos);
  EXPECT_NE(g.find("set arrow 1 from 0.5, graph 0 to 0.5, graph 1 nohead"), std::string::npos);
}

TEST_F(PlotsTest, FormatsAreChosenAndAnUnknownOneIsRefusedNamingTheFlag) {
  EXPECT_EQ(*ParseFigureFormats("png,svg", "--formats"), (std::vector<std::string>{"png", "svg"}));
  EXPECT_EQ(*ParseFigureFormats(" svg ,SVG", "--formats"), (std::vector<std::string>{"svg"}));
  const auto pdf = ParseFigureFormats("png,pdf", "--formats");
  ASSERT_FALSE(pdf.ok());
  EXPECT_EQ(pdf.status().message(), "--formats: unknown figure format 'pdf' (known: png, svg)");
  const auto none = ParseFigureFormats(",", "--formats");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().message(), "--formats: give at least one of png, svg");
  FigureSet set = Set();
  set.formats = {"svg"};
  set.series.push_back(Series(set.out_dir, "pd", "rad", {}));
  const std::string g = GnuplotScript(set);
  EXPECT_NE(g.find("set terminal svg"), std::string::npos);
  EXPECT_EQ(g.find("pngcairo"), std::string::npos);
  EXPECT_EQ(g.find(".png'"), std::string::npos);
}

// One run completes with |u| ≤ 1; one diverges after two samples (one of them NaN) and its
// full-rate tail blows up to 1e12 and inf. Every figure is drawn; the u panels' scale is the
// completed run's, widened to show the blow-up leaving the panel, not flattened by it.
TEST_F(PlotsTest, ADivergedRunWithFewAndNonFiniteSamplesIsDrawnInEveryPanel) {
  if (FindGnuplot().empty()) GTEST_SKIP() << "no gnuplot";
  FigureSet set = Set();
  set.fault_time = 0.5;
  PlotSeries completed = Series(set.out_dir, "proposed_known", "rad", {});
  PlotSeries diverged = Series(set.out_dir, "proposed", "rad", kProposedStates);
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
  auto written = WriteFigures(set);
  ASSERT_TRUE(written.ok()) << written.status();
  EXPECT_TRUE(written->failures.empty()) << absl::StrJoin(written->failures, "\n");
  for (const std::string& stem : FigureStems(set)) {
    for (const char* ext : {".png", ".svg"}) {
      const fs::path figure = fs::path(set.out_dir) / (stem + ext);
      EXPECT_TRUE(fs::exists(figure) && fs::file_size(figure) > 1000) << figure;
    }
  }
  const std::string g = ReadText(fs::path(set.out_dir) / "plot.gp");
  // The tail is part of the diverged run's lines (same colour, no legend entry).
  EXPECT_NE(g.find("'proposed/divergence_tail.csv' skip 1 using 1:(fin($10)) with lines lw 1.5 "
                   "lc rgb '#d55e00' notitle"),
            std::string::npos)
      << g;
  // The u_1 panel (the first panel of control_input): the completed run spans [-1, 1], the
  // blow-up widens it by at most 3 spans each way, so it is seen leaving the panel.
  const std::size_t input = g.find("# figure control_input");
  ASSERT_NE(input, std::string::npos);
  const auto ranges = YRanges(g.substr(input));
  ASSERT_FALSE(ranges.empty());
  const auto [lo, hi] = ranges.front();
  EXPECT_LT(lo, -0.9);
  EXPECT_GT(hi, 2.5) << "the diverged run's tail widens the scale";
  EXPECT_LT(hi, 10.0) << "but does not flatten the completed run";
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
  const std::string g = GnuplotScript(set);
  const std::size_t states = g.find("# figure adaptive_states");
  ASSERT_NE(states, std::string::npos) << g;
  const auto ranges = YRanges(g.substr(states));
  ASSERT_GE(ranges.size(), 3u);
  const auto [lo, hi] = ranges[2];  // zeta, theta_hat, hbar
  EXPECT_LT(lo, -0.5) << "the crossing of 0 and some of the negative side are drawn";
  EXPECT_GT(lo, -10.0) << "the blow-up to -1e4 leaves the panel instead of flattening it";
  EXPECT_GT(hi, 1.09);
  EXPECT_LT(hi, 1.5);
}

// proposed declares ζ, θ̂ and ħ; song_huang only θ̂. The legend beside the ζ panel names
// proposed alone, so the θ̂ panel gets its own legend (song_huang is named somewhere); the ħ
// panel, whose run is named already, gets none.
TEST_F(PlotsTest, EveryRunDrawnInAFigureIsNamedInOneOfItsLegends) {
  FigureSet set = Set();
  set.series.push_back(Series(set.out_dir, "proposed", "rad", kProposedStates));
  set.series.push_back(
      Series(set.out_dir, "song_huang", "rad", {{"theta_hat", "", 1, false, true}}));
  for (const PlotSeries& s : set.series) {
    WriteCsv(s.csv_path, s, 3, 0.01, [](double, const std::string&) { return std::string("1"); });
  }
  const std::string g = GnuplotScript(set);
  const std::size_t begin = g.find("# figure adaptive_states");
  ASSERT_NE(begin, std::string::npos) << g;
  const std::string figure = g.substr(begin, g.find("unset multiplot", begin) - begin);
  std::vector<std::string> keys;
  for (std::size_t at = figure.find("set key"); at != std::string::npos;
       at = figure.find("set key", at + 1)) {
    keys.push_back(figure.substr(at, figure.find('\n', at) - at));
  }
  ASSERT_EQ(keys.size(), 3u) << figure;  // zeta, theta_hat, hbar
  EXPECT_NE(keys[0], "set key off");
  EXPECT_NE(keys[1], "set key off") << "song_huang's theta_hat is named nowhere else";
  EXPECT_EQ(keys[2], "set key off");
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

TEST_F(PlotsTest, PlotGpRunsFromInsideItsOutputDirectory) {
  if (FindGnuplot().empty()) GTEST_SKIP() << "no gnuplot";
  FigureSet set = Set();
  set.formats = {"png"};
  PlotSeries s = Series(set.out_dir, "pd", "rad", {});
  WriteCsv(s.csv_path, s, 50, 0.02, [](double t, const std::string&) { return absl::StrCat(t); });
  set.series = {s};
  auto written = WriteFigures(set);
  ASSERT_TRUE(written.ok()) << written.status();
  ASSERT_TRUE(written->failures.empty()) << absl::StrJoin(written->failures, "\n");
  const std::string g = ReadText(fs::path(set.out_dir) / "plot.gp");
  EXPECT_EQ(g.find(dir_.string()), std::string::npos) << "no absolute path: " << g;
  for (const std::string& f : written->files) fs::remove(f);
  // Redrawn by hand from inside the directory (and from nowhere else).
  const std::string command = absl::StrCat("cd '", set.out_dir, "' && '", FindGnuplot(),
                                           "' plot.gp > /dev/null 2>&1");
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  for (const std::string& stem : FigureStems(set)) {
    const fs::path figure = fs::path(set.out_dir) / (stem + ".png");
    EXPECT_TRUE(fs::exists(figure) && fs::file_size(figure) > 1000) << figure;
  }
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
