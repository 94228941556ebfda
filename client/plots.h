#pragma once
// Figures from the written trajectories, PNG and SVG, drawn by gnuplot (Debian gnuplot-nox):
// tracking error per joint, control input per joint, ‖e‖ on a log axis, and every signal the
// runs' controllers declare (scalars such as ζ, θ̂, ħ(ζ) in one figure, one figure per per-joint
// signal such as s) — runs overlaid, the fault time marked, axes labelled with the units the
// run headers give (the paper's Figs. 5–10).

#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace armbench::client {

/// One signal of a series, as its RunHeader declares it.
struct PlotSignal {
  std::string name;  ///< "zeta"
  std::string unit;  ///< "rad/s"; empty when dimensionless
  int width{1};
  bool per_joint{false};        ///< CSV columns name1..namem
  bool from_controller{false};  ///< declared by the run's controller
};

struct PlotSeries {
  std::string label;     ///< legend entry ("proposed", "song_huang (diverged at t = 0.0087 s)")
  std::string csv_path;  ///< its trajectory.csv
  std::string tail_csv_path;  ///< divergence_tail.csv of a diverged run; empty when none
  std::vector<std::string> columns;  ///< its CSV header (controllers differ in their signals)
  std::vector<PlotSignal> signals;   ///< its RunHeader's signals, in order
  double end_time{0};                ///< where its samples end [s] (a diverged run ends early)
};

struct FigureSet {
  std::string out_dir;               ///< figures and plot.gp go here
  std::string title;                 ///< "paper-arm3"
  int dof{0};                        ///< joints m
  std::optional<double> fault_time;  ///< [s]; marked when present
  /// > 0: the control-input panels' y range covers t >= clip_before only [s] (the start-up
  /// transient of a high-gain law would otherwise flatten the rest).
  double clip_before{0};
  std::vector<PlotSeries> series;
};

/// The gnuplot executable: $ARMBENCH_GNUPLOT if set (empty or missing: none), else `gnuplot` on
/// PATH; empty when there is none.
std::string FindGnuplot();

/// The gnuplot script that draws every figure of `set` in both formats.
std::string GnuplotScript(const FigureSet& set);

/// The stems of the figures GnuplotScript(set) draws ("tracking_error", …, "s").
std::vector<std::string> FigureStems(const FigureSet& set);
/// Writes `script` to out_dir/script_name and runs gnuplot on it (its output in
/// out_dir/gnuplot.log, removed when empty). NotFound when there is no gnuplot.
absl::Status RunGnuplot(const std::string& out_dir, const std::string& script_name,
                        const std::string& script);

/// Writes out_dir/plot.gp and runs gnuplot on it (its output in out_dir/gnuplot.log). Returns
/// the figure files written. NotFound when there is no gnuplot.
absl::StatusOr<std::vector<std::string>> WriteFigures(const FigureSet& set);

}  // namespace armbench::client
