#pragma once
// The figures of a run or a comparison (client/figures/plots.h draws them): the runs' CSVs as
// series, captioned with what was run (client/figures/figure_title.h), and what became of them
// said on stdout and stderr.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "armbench/v1/armbench.pb.h"
#include "client/figures/plots.h"
#include "client/runner.h"

namespace armbench::client {

struct RunFigureOptions {
  std::string out_dir;                             ///< the figures, plot.gp and gnuplot.log
  std::vector<std::string> formats{"png", "svg"};  ///< of kFigureFormats
  std::string scenario_file;                       ///< --scenario, for the title; empty: none
  FigureSize size;                                 ///< --figure-size
  std::optional<std::pair<double, double>> window;  ///< --window [s]
};

/// Draws the figures of `runs`, started from `preset` (null: a standalone scenario). Returns the
/// files written (figures, plot.gp, gnuplot.log) for the manifest. No figure is no error: a
/// note on stderr says why (no samples, no gnuplot, a figure gnuplot failed on).
std::vector<std::string> DrawRunFigures(const RunFigureOptions& options, const v1::Preset* preset,
                                        const std::vector<RunRecord>& runs);

}  // namespace armbench::client
