#include "client/plots.h"

#include <gtest/gtest.h>

namespace armbench::client {
namespace {

// A series as commands.cc builds it from a RunHeader: the loop's signals for m = 2, then
// `own` (the controller's).
PlotSeries Series(const std::string& label, const std::string& position_unit,
                  const std::vector<PlotSignal>& own) {
  PlotSeries s;
  s.label = label;
  s.csv_path = label + "/trajectory.csv";
  s.end_time = 1.0;
  const std::string input_unit = position_unit.empty() ? "" : "N·m";
  std::vector<PlotSignal> signals = {{"t", "s", 1, false, false},
                                     {"q", position_unit, 2, true, false},
                                     {"e", position_unit, 2, true, false},
                                     {"u", input_unit, 2, true, false},
                                     {"u_min", input_unit, 2, true, false},
                                     {"u_max", input_unit, 2, true, false}};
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

TEST(Plots, EveryControllerSignalGetsAPanelLabelledWithItsUnit) {
  FigureSet set;
  set.out_dir = "out";
  set.title = "test";
  set.dof = 2;
  set.series.push_back(Series("proposed", "rad",
                              {{"s", "rad/s", 2, true, true},
                               {"zeta", "", 1, false, true},
                               {"theta_hat", "", 1, false, true},
                               {"hbar", "", 1, false, true}}));
  set.series.push_back(Series("pd", "rad", {}));
  set.series.push_back(Series("custom", "rad", {{"w", "N·m", 1, false, true}}));
  EXPECT_EQ(FigureStems(set), (std::vector<std::string>{"tracking_error", "control_input",
                                                         "error_norm", "s", "adaptive_states"}));
  const std::string g = GnuplotScript(set);
  EXPECT_NE(g.find("set ylabel 'e_1 [rad]'"), std::string::npos) << g;
  EXPECT_NE(g.find("set ylabel 'u_2 [N·m]'"), std::string::npos);
  EXPECT_NE(g.find("set ylabel 's_2 [rad/s]'"), std::string::npos);
  EXPECT_NE(g.find("set ylabel 'zeta'"), std::string::npos);
  EXPECT_NE(g.find("set ylabel 'w [N·m]'"), std::string::npos);
  EXPECT_NE(g.find("set ylabel 'theta\\_hat'"), std::string::npos);  // literal, not subscript
  EXPECT_NE(g.find("controller states: zeta, theta_hat, hbar, w"), std::string::npos);
  // zeta is column 1 + 2·5 + 2 + 1 = 14 of proposed's file; pd's file has no such line.
  EXPECT_NE(g.find("'proposed/trajectory.csv' skip 1 using 1:14 "), std::string::npos);
  // w is column 12 of custom's file (its controller declares nothing else).
  EXPECT_NE(g.find("'custom/trajectory.csv' skip 1 using 1:12 "), std::string::npos);
  // u_2's envelope band: u_min2 is column 9, u_max2 column 11.
  EXPECT_NE(g.find("'pd/trajectory.csv' skip 1 using 1:9:11 with filledcurves"),
            std::string::npos);
}

TEST(Plots, ADimensionlessPlantGetsNoUnitsAndALawWithoutSignalsNoStateFigure) {
  FigureSet set;
  set.out_dir = "out";
  set.title = "mimo";
  set.dof = 2;
  set.series.push_back(Series("pd", "", {}));
  EXPECT_EQ(FigureStems(set),
            (std::vector<std::string>{"tracking_error", "control_input", "error_norm"}));
  const std::string g = GnuplotScript(set);
  EXPECT_NE(g.find("set ylabel 'e_1'"), std::string::npos) << g;
  EXPECT_EQ(g.find("[rad]"), std::string::npos);
  EXPECT_EQ(g.find("[N·m]"), std::string::npos);
}

}  // namespace
}  // namespace armbench::client
