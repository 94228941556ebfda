#pragma once
// Figures from the written trajectories, drawn by gnuplot (Debian gnuplot-nox) in PNG, SVG, PDF
// and LaTeX (cairolatex), like the paper's Figs. 5–10: q_d over q per joint, the tracking error
// per joint, the commanded u and the applied u_a per joint (each with its min/max band over every
// sample's decimation window), ‖e‖ on a log axis, ρ(t) per actuator, and every signal the runs'
// controllers declare (scalars such as ζ, θ̂, ħ(ζ) in one figure, one figure per per-joint signal
// such as s; a law that declares none gets no state figure). Runs are overlaid, each law in its
// own colour and dash (sim/palette.h), the fault time marked above the data, one legend
// above the panels, axes labelled with the paper's symbols and the units the run headers give.
//
// Each figure is drawn from the M4 reduction of its curves (sim/m4.h) at the pixel
// columns of its plot area, written beside its script (plot/STEM.dat, plot/STEM.gp), and the
// figures are drawn in parallel, one gnuplot per figure. The y ranges are computed here from the
// CSVs' finite values: a run that diverged (or has one sample) is drawn, its blow-up leaves the
// panel instead of flattening the other runs, and a run that diverged within the first 1% of the
// horizon gets an inset in error_norm over its time span, where the blow-up is seen in the
// overview, and a figure of that span (divergence), ‖e‖ and ‖u‖ close up.

#include <optional>
#include <string>
#include <utility>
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
  std::string law;       ///< its controller's registry name ("song_huang"): its colour and dash
  std::string csv_path;  ///< its trajectory.csv
  std::string tail_csv_path;  ///< divergence_tail.csv of a diverged run; empty when none
  std::vector<std::string> columns;  ///< its CSV header (controllers differ in their signals)
  std::vector<PlotSignal> signals;   ///< its RunHeader's signals, in order
  double end_time{0};                ///< where its samples end [s] (a diverged run ends early)
  bool diverged{false};              ///< its values do not set the panels' scale alone
};

/// A figure's physical size: IEEE's column (3.5 in) or page (7.16 in) width, or W×H inches.
struct FigureSize {
  double width_in{7.16};
  /// > 0: the whole figure's height; 0: as many panel heights as the figure has panels.
  double height_in{0};
};

/// "column", "page" or "WxH" (inches, e.g. "5x3"); an error naming `flag` and the forms.
absl::StatusOr<FigureSize> ParseFigureSize(const std::string& text, const std::string& flag);

/// "T0,T1" [s], 0 <= T0 < T1; an error naming `flag` and the bound.
absl::StatusOr<std::pair<double, double>> ParseTimeWindow(const std::string& text,
                                                          const std::string& flag);

struct FigureSet {
  std::string out_dir;               ///< figures, plot.gp and plot/ go here
  /// What was run: "paper-arm3, faults.polarity=negative" (wrapped at its commas).
  std::string title;
  int dof{0};                        ///< joints m
  std::optional<double> fault_time;  ///< [s]; marked when present
  /// > 0: the u and u_a panels are scaled by t >= clip_before [s]; the start-up transient of a
  /// high-gain law widens them by at most 3 spans and is clipped beyond (it would otherwise
  /// flatten the rest).
  double clip_before{0};
  /// The runs' horizon [s] (options.duration); 0: the longest run's end. A run that diverged
  /// within 1% of it gets error_norm's inset and the divergence figure.
  double duration{0};
  std::vector<PlotSeries> series;
  std::vector<std::string> formats{"png", "svg"};  ///< of kFigureFormats
  FigureSize size;
  /// Set: the time-series figures draw [first, second] s alone (--window), scaled to it.
  std::optional<std::pair<double, double>> window;
  /// false: every sample is written for gnuplot, not the M4 reduction (the pixel test's
  /// reference).
  bool reduce{true};
};

/// The figure formats WriteFigures draws: PNG (150 dpi), SVG, PDF (cairo) and tex (cairolatex:
/// tex/STEM.tex typesets the labels with LaTeX over tex/STEM.pdf).
inline constexpr const char* kFigureFormats[] = {"png", "svg", "pdf", "tex"};

/// The formats of a comma-separated list ("png,svg", spaces ignored); an error naming `flag` and
/// the known formats for an unknown or empty one.
absl::StatusOr<std::vector<std::string>> ParseFigureFormats(const std::string& list,
                                                            const std::string& flag);

/// The figure flags' --help, one wording for every command that draws.
inline constexpr const char* kFormatsHelp = "figure formats, comma separated: png, svg, pdf, tex "
                                           "(tex: cairolatex, labels typeset by LaTeX)";
inline constexpr const char* kFigureSizeHelp =
    "figure width: column (3.5 in), page (7.16 in) or WxH in inches";
inline constexpr const char* kWindowHelp = "draw the time window T0,T1 [s] alone (e.g. 0,0.5)";

/// The file a figure `stem` is drawn to in `format`, relative to the output directory
/// ("error_norm.png", "tex/error_norm.tex").
std::string FigureFileName(const std::string& stem, const std::string& format);

/// Plain UTF-8 text as LaTeX typesets it literally (the tex format's labels): \ _ % & # $ { } ^ ~
/// escaped, the paper's symbols (ζ, θ̂, ħ, ρ, q̇, ·, ², ‖) in math mode.
std::string LatexEscaped(const std::string& text);

/// `text` as a gnuplot single-quoted string (a ' in it doubled).
std::string GnuplotQuoted(const std::string& text);

/// `text` as a gnuplot double-quoted string, in which "\n" breaks the line.
std::string GnuplotDoubleQuoted(const std::string& text);

/// `text` broken into lines of at most `width` characters at its ", " separators (titles).
std::string WrapAtCommas(const std::string& text, std::size_t width);

/// The gnuplot executable: $ARMBENCH_GNUPLOT if set (empty or missing: none), else `gnuplot` on
/// PATH; empty when there is none.
std::string FindGnuplot();

/// The stems of the figures WriteFigures(set) draws ("tracking_error", …, "s").
std::vector<std::string> FigureStems(const FigureSet& set);

/// The scripts WriteFigures(set) writes, by stem ("plot/STEM.gp"), in FigureStems' order; each
/// draws its figure in every format from plot/STEM.dat, run from set.out_dir.
std::vector<std::pair<std::string, std::string>> FigureScripts(const FigureSet& set);

/// Writes `script` to out_dir/script_name and runs gnuplot on it inside out_dir, so that the
/// script's relative paths hold there when a user reruns it (its output in out_dir/gnuplot.log,
/// removed when empty). NotFound when there is no gnuplot.
absl::Status RunGnuplot(const std::string& out_dir, const std::string& script_name,
                        const std::string& script);

/// What WriteFigures drew.
struct FiguresWritten {
  std::vector<std::string> files;     ///< the figure files written
  std::vector<std::string> scripts;   ///< plot/STEM.gp and plot/STEM_*dpi.dat of every figure
  double seconds{0};                  ///< how long they took to draw, wall time
  /// One line per figure gnuplot failed on: "control_input (control_input.png): gnuplot: …"
  /// (the first lines of gnuplot's error). The other figures are still drawn.
  std::vector<std::string> failures;
};

/// Writes plot/STEM.{dat,gp} per figure and out_dir/plot.gp (which loads them all), and runs one
/// gnuplot per figure from out_dir, as many at once as there are cores (their output in
/// out_dir/gnuplot.log). NotFound when there is no gnuplot.
absl::StatusOr<FiguresWritten> WriteFigures(const FigureSet& set);

}  // namespace armbench::client
