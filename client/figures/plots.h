#pragma once
// Figures from the written trajectories, PNG and/or SVG, drawn by gnuplot (Debian gnuplot-nox),
// like the paper's Figs. 5–10: q vs q_d per joint, the tracking error per joint, the commanded u
// and the applied u_a per joint (each with its min/max band over every sample's decimation
// window), ‖e‖ on a log axis, ρ(t) per actuator, and every signal the runs' controllers declare
// (scalars such as ζ, θ̂, ħ(ζ) in one figure, one figure per per-joint signal such as s; a law
// that declares none gets no state figure). Runs are overlaid, the fault time marked, legends
// outside the data, axes labelled with the units the run headers give. The y ranges are computed
// here from the CSVs' finite values: a run that diverged (or has one sample) is drawn, its
// blow-up leaves the panel instead of flattening the other runs.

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
  bool diverged{false};              ///< its values do not set the panels' scale alone
};

struct FigureSet {
  std::string out_dir;               ///< figures and plot.gp go here
  /// What was run: "paper-arm3, faults.polarity=negative" (wrapped at its commas).
  std::string title;
  int dof{0};                        ///< joints m
  std::optional<double> fault_time;  ///< [s]; marked when present
  /// > 0: the u and u_a panels are scaled by t >= clip_before [s]; the start-up transient of a
  /// high-gain law widens them by at most 3 spans and is clipped beyond (it would otherwise
  /// flatten the rest).
  double clip_before{0};
  std::vector<PlotSeries> series;
  std::vector<std::string> formats{"png", "svg"};  ///< of kFigureFormats
};

/// The figure formats WriteFigures draws ("png", "svg").
inline constexpr const char* kFigureFormats[] = {"png", "svg"};

/// The formats of a comma-separated list ("png,svg", spaces ignored); an error naming `flag` and
/// the known formats for an unknown or empty one.
absl::StatusOr<std::vector<std::string>> ParseFigureFormats(const std::string& list,
                                                            const std::string& flag);

/// `text` as a gnuplot single-quoted string (a ' in it doubled).
std::string GnuplotQuoted(const std::string& text);

/// The gnuplot executable: $ARMBENCH_GNUPLOT if set (empty or missing: none), else `gnuplot` on
/// PATH; empty when there is none.
std::string FindGnuplot();

/// The gnuplot script that draws every figure of `set` in its formats. It reads the CSVs (for
/// the y ranges) and names them relative to set.out_dir: it runs from inside that directory
/// (`cd DIR && gnuplot plot.gp`).
std::string GnuplotScript(const FigureSet& set);

/// The stems of the figures GnuplotScript(set) draws ("tracking_error", …, "s").
std::vector<std::string> FigureStems(const FigureSet& set);
/// Writes `script` to out_dir/script_name and runs gnuplot on it inside out_dir, so that the
/// script's relative paths hold there when a user reruns it (its output in out_dir/gnuplot.log,
/// removed when empty). NotFound when there is no gnuplot.
absl::Status RunGnuplot(const std::string& out_dir, const std::string& script_name,
                        const std::string& script);

/// What WriteFigures drew.
struct FiguresWritten {
  std::vector<std::string> files;     ///< the figure files written
  /// One line per figure gnuplot failed on: "control_input (control_input.png): gnuplot: …"
  /// (the first lines of gnuplot's error). The figures after it are still drawn.
  std::vector<std::string> failures;
};

/// Writes out_dir/plot.gp and runs gnuplot on it from out_dir (its output in out_dir/gnuplot.log).
/// NotFound when there is no gnuplot.
absl::StatusOr<FiguresWritten> WriteFigures(const FigureSet& set);

}  // namespace armbench::client
