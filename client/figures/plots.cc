#include "client/figures/plots.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/str_split.h"

extern char** environ;

namespace armbench::client {
namespace {

namespace fs = std::filesystem;

// A gnuplot double-quoted string: "\n" breaks the line.
std::string DoubleQuote(const std::string& text) {
  return absl::StrCat("\"", absl::StrReplaceAll(text, {{"\\", "\\\\"}, {"\"", "\\\""}, {"\n", "\\n"}}),
                      "\"");
}

// `text` broken into lines of at most `width` characters at its ", " separators.
std::string Wrap(const std::string& text, std::size_t width) {
  std::string out, line;
  for (absl::string_view part : absl::StrSplit(text, ", ")) {
    if (!line.empty() && line.size() + 2 + part.size() > width) {
      absl::StrAppend(&out, line, ",\n");
      line.clear();
    } else if (!line.empty()) {
      line += ", ";
    }
    absl::StrAppend(&line, part);
  }
  return out + line;
}

// The 1-based CSV column of `name` in a series' file; 0 when it has none.
int Column(const PlotSeries& series, const std::string& name) {
  const auto it = std::find(series.columns.begin(), series.columns.end(), name);
  return it == series.columns.end() ? 0 : static_cast<int>(it - series.columns.begin()) + 1;
}

// The signal `name` of the first series that records it; null when none does.
const PlotSignal* FindSignal(const FigureSet& set, const std::string& name) {
  for (const PlotSeries& series : set.series) {
    for (const PlotSignal& signal : series.signals) {
      if (signal.name == name) return &signal;
    }
  }
  return nullptr;
}

// A signal name as gnuplot's enhanced text shows it literally (theta_hat, not theta subscript h).
std::string Literal(const std::string& name) {
  return absl::StrReplaceAll(name, {{"_", "\\_"}});
}

// "label [unit]", or the label alone when dimensionless; `label` is enhanced text (e_1: e₁).
std::string Label(const std::string& label, const std::string& unit) {
  return unit.empty() ? label : absl::StrCat(label, " [", unit, "]");
}

constexpr const char* kColors[] = {"#0072b2", "#d55e00", "#009e73", "#cc79a7",
                                   "#e69f00", "#56b4e9", "#000000", "#f0e442"};
const char* Color(std::size_t k) { return kColors[k % (sizeof(kColors) / sizeof(kColors[0]))]; }

// A series with fewer rows than this is drawn with points too (a line of one sample is nothing).
constexpr std::size_t kFewRows = 30;

// --- The CSVs' values, for the y ranges -------------------------------------------------------

// A trajectory.csv as columns; values that are not finite numbers ("nan", "inf") are NaN.
struct CsvData {
  std::vector<std::vector<double>> columns;  // by 0-based column
  std::size_t rows{0};
};

CsvData ReadCsv(const std::string& path) {
  CsvData data;
  if (path.empty()) return data;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return data;
  const std::size_t width = std::vector<absl::string_view>(absl::StrSplit(line, ',')).size();
  data.columns.assign(width, {});
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::size_t c = 0;
    for (absl::string_view field : absl::StrSplit(line, ',')) {
      if (c >= width) break;
      double value = 0;
      if (!absl::SimpleAtod(field, &value) || !std::isfinite(value)) {
        value = std::numeric_limits<double>::quiet_NaN();
      }
      data.columns[c++].push_back(value);
    }
    for (; c < width; ++c) data.columns[c].push_back(std::numeric_limits<double>::quiet_NaN());
    ++data.rows;
  }
  return data;
}

struct SeriesData {
  CsvData main, tail;
};

// What a panel draws: a line (one column, or ‖·‖₂ of several), a min/max band, or the reference.
struct Curve {
  enum Kind { kLine, kBand, kReference };
  Kind kind{kLine};
  std::size_t series{0};
  std::vector<int> columns;  // 1-based; kLine with several: sqrt of the sum of their squares
};

struct Panel {
  std::string ylabel;
  std::vector<Curve> curves;
  bool log_y{false};
  bool key{false};          // draw the legend (outside the data) next to this panel
  double clip_before{0};    // > 0: the scale is set by t >= clip_before (see FigureSet)
};

struct FigureSpec {
  std::string stem;
  std::string title;
  std::vector<Panel> panels;
};

// The value of `curve` (its first column for a band) in `row` of `data`; NaN when not finite.
double CurveValue(const Curve& curve, const CsvData& data, std::size_t row, std::size_t which) {
  const auto at = [&](int column) {
    const std::size_t c = static_cast<std::size_t>(column - 1);
    return c < data.columns.size() ? data.columns[c][row] : std::numeric_limits<double>::quiet_NaN();
  };
  if (curve.kind == Curve::kBand || curve.columns.size() == 1) return at(curve.columns[which]);
  double sum = 0;
  for (int column : curve.columns) sum += at(column) * at(column);
  return std::sqrt(sum);
}

// A value range, in log10 for a log axis.
struct Extent {
  double lo{std::numeric_limits<double>::infinity()};
  double hi{-std::numeric_limits<double>::infinity()};
  bool empty() const { return !(lo <= hi); }
  void Add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
};

// The y range of a panel. The scale is set by the runs that did not diverge (after clip_before when
// that is set and they reach 2·clip_before); the other values (a diverged run, its tail, a start-up
// transient) may widen it by up to 3 of its spans each way, and what lies beyond is clipped at the
// panel's border, so the blow-up is seen leaving the panel without flattening the rest. A sign
// change is never clipped away: when the other values cross zero, the base takes in 0 (ħ(ζ) turning
// negative as the Nussbaum search leaves its lobe is what the diagnosis of such a divergence names,
// and the panel shows it). With no such base, the diverged runs' samples before the last tenth of
// their time set it, then all their samples, then their tails. Returns "set yrange [...]" (a fixed
// range: gnuplot never autoscales onto no points).
std::string RangeCommand(const FigureSet& set, const std::vector<SeriesData>& data,
                         const Panel& panel) {
  Extent healthy, diverged_main, rest;
  for (const Curve& curve : panel.curves) {
    const PlotSeries& series = set.series[curve.series];
    const SeriesData& d = data[curve.series];
    const bool clip = panel.clip_before > 0 && series.end_time >= 2 * panel.clip_before;
    const std::size_t values = curve.kind == Curve::kBand ? 2 : 1;
    const auto add = [&](const CsvData& csv, bool is_tail) {
      for (std::size_t row = 0; row < csv.rows; ++row) {
        const double t = csv.columns.empty() ? 0 : csv.columns[0][row];
        for (std::size_t w = 0; w < values; ++w) {
          double v = CurveValue(curve, csv, row, w);
          if (!std::isfinite(v)) continue;
          if (panel.log_y) {
            if (!(v > 0)) continue;
            v = std::log10(v);
          }
          // A diverged run's last tenth is where it blows up: not part of the scale.
          const bool blow_up = series.diverged && series.end_time > 0 && t > 0.9 * series.end_time;
          if (is_tail || blow_up || (clip && !(t >= panel.clip_before))) {
            rest.Add(v);
          } else if (series.diverged) {
            diverged_main.Add(v);
          } else {
            healthy.Add(v);
          }
        }
      }
    };
    add(d.main, false);
    add(d.tail, true);
  }
  Extent base = healthy, extra = rest;
  if (!diverged_main.empty()) {
    if (base.empty()) {
      base = diverged_main;
    } else {
      extra.Add(diverged_main.lo);
      extra.Add(diverged_main.hi);
    }
  }
  if (base.empty()) std::swap(base, extra);
  if (!panel.log_y && !base.empty() && !extra.empty() &&
      ((base.lo > 0 && extra.lo <= 0) || (base.hi < 0 && extra.hi >= 0))) {
    base.Add(0.0);
  }
  double lo = -1, hi = 1;
  if (panel.log_y) lo = -3, hi = 0;
  if (!base.empty()) {
    lo = base.lo;
    hi = base.hi;
    // A nearly constant base (a state that has not moved yet) still leaves room to show more.
    const double magnitude = std::max(std::abs(lo), std::abs(hi));
    double span = std::max(hi - lo, panel.log_y ? 0.0 : 0.05 * magnitude);
    if (!(span > 0)) span = panel.log_y ? 1.0 : 1e-9;
    const double cap = panel.log_y ? std::max(3 * span, 1.0) : 3 * span;
    if (!extra.empty()) {
      lo = std::min(lo, std::max(extra.lo, lo - cap));
      hi = std::max(hi, std::min(extra.hi, hi + cap));
    }
    if (!(hi > lo)) {
      lo -= 0.5 * span;
      hi += 0.5 * span;
    }
    const double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
  }
  if (panel.log_y) {
    return absl::StrCat("set yrange [", std::pow(10.0, lo), ":", std::pow(10.0, hi), "]\n");
  }
  return absl::StrCat("set yrange [", lo, ":", hi, "]\n");
}

// `path` relative to `dir` (plot.gp runs from inside its output directory).
std::string RelativeTo(const std::string& path, const std::string& dir) {
  std::error_code ec;
  const fs::path absolute_path = fs::absolute(path, ec);
  const fs::path absolute_dir = fs::absolute(dir.empty() ? "." : dir, ec);
  const fs::path relative = absolute_path.lexically_normal().lexically_relative(absolute_dir.lexically_normal());
  return relative.empty() ? path : relative.string();
}

// The `using` expression of a curve, each value through fin() (not finite: a gap).
std::string Using(const Curve& curve) {
  const auto value = [](int column) { return absl::StrCat("$", column); };
  if (curve.kind == Curve::kBand) {
    return absl::StrCat("1:(fin(", value(curve.columns[0]), ")):(fin(", value(curve.columns[1]),
                        "))");
  }
  if (curve.columns.size() == 1) return absl::StrCat("1:(fin(", value(curve.columns[0]), "))");
  std::vector<std::string> squares;
  for (int column : curve.columns) squares.push_back(absl::StrCat(value(column), "**2"));
  return absl::StrCat("1:(fin(sqrt(", absl::StrJoin(squares, "+"), ")))");
}

// The plot elements of a curve: its samples, and the diverged run's tail in the same style
// without a legend entry.
std::vector<std::string> Elements(const FigureSet& set, const std::vector<SeriesData>* data,
                                  const Curve& curve) {
  const PlotSeries& series = set.series[curve.series];
  std::string style, tail_style;
  std::string title;
  switch (curve.kind) {
    case Curve::kBand:
      style = absl::StrCat("with filledcurves fs transparent solid 0.25 noborder lc rgb '",
                           Color(curve.series), "'");
      break;
    case Curve::kReference:
      style = "with lines dt 2 lw 1.2 lc rgb '#000000'";
      title = "q_d";
      break;
    case Curve::kLine: {
      const bool few = data != nullptr && (*data)[curve.series].main.rows < kFewRows;
      style = absl::StrCat(few ? "with linespoints pt 7 ps 0.6" : "with lines", " lw 1.5 lc rgb '",
                           Color(curve.series), "'");
      title = series.label;
      tail_style = absl::StrCat("with lines lw 1.5 lc rgb '", Color(curve.series), "'");
      break;
    }
  }
  if (tail_style.empty()) tail_style = style;
  std::vector<std::string> out;
  const std::string using_expr = Using(curve);
  out.push_back(absl::StrCat(
      GnuplotQuoted(RelativeTo(series.csv_path, set.out_dir)), " skip 1 using ", using_expr, " ",
      style, " ",
      title.empty() ? "notitle" : absl::StrCat("title ", GnuplotQuoted(title), " noenhanced")));
  std::error_code ec;
  if (!series.tail_csv_path.empty() && fs::exists(series.tail_csv_path, ec)) {
    out.push_back(absl::StrCat(GnuplotQuoted(RelativeTo(series.tail_csv_path, set.out_dir)),
                               " skip 1 using ", using_expr, " ", tail_style, " notitle"));
  }
  return out;
}

// The end of the time axis: the longest run's last sample (its tail's included).
double TimeEnd(const FigureSet& set, const std::vector<SeriesData>* data) {
  double end = 0;
  for (std::size_t k = 0; k < set.series.size(); ++k) {
    end = std::max(end, set.series[k].end_time);
    if (data == nullptr) continue;
    for (const CsvData* csv : {&(*data)[k].main, &(*data)[k].tail}) {
      if (csv->columns.empty()) continue;
      for (double t : csv->columns[0]) {
        if (std::isfinite(t)) end = std::max(end, t);
      }
    }
  }
  return end > 0 ? end : 1.0;
}

// One figure: panels stacked vertically, the time axis labelled on the bottom panel, the legend
// right of the first panel (outside the data), and right of any later panel that draws a run the
// legends above do not name (the controller-state panels of runs with other laws: θ̂ of
// song_huang under ζ of proposed alone).
std::string Figure(const FigureSet& set, const std::vector<SeriesData>* data,
                   const FigureSpec& figure, const std::string& terminal, const std::string& file) {
  std::string g;
  absl::StrAppend(&g, "# figure ", figure.stem, "\n", terminal, "\n");
  absl::StrAppend(&g, "set output ", GnuplotQuoted(file), "\n");
  absl::StrAppend(&g, "set multiplot layout ", figure.panels.size(), ",1 title ",
                  DoubleQuote(absl::StrCat(Wrap(set.title, 110), "\n", figure.title)),
                  " noenhanced\n");
  absl::StrAppend(&g, "set xrange [0:", TimeEnd(set, data), "]\n");
  std::set<std::size_t> named;  // the series the legends so far list
  for (std::size_t p = 0; p < figure.panels.size(); ++p) {
    const Panel& panel = figure.panels[p];
    bool key = panel.key;
    for (const Curve& curve : panel.curves) {
      if (curve.kind == Curve::kLine && !named.contains(curve.series)) key = true;
    }
    if (key) {
      for (const Curve& curve : panel.curves) {
        if (curve.kind == Curve::kLine) named.insert(curve.series);
      }
    }
    absl::StrAppend(&g, "set ylabel ", GnuplotQuoted(panel.ylabel), "\n");
    absl::StrAppend(&g, "set xlabel ", GnuplotQuoted(p + 1 == figure.panels.size() ? "t [s]" : ""),
                    "\n");
    absl::StrAppend(&g, panel.log_y ? "set logscale y\nset format y '10^{%L}'\n"
                                    : "unset logscale y\nset format y '% g'\n");
    absl::StrAppend(&g, key ? "set key at screen 0.715, graph 1 left top Left reverse "
                                    "nobox noopaque samplen 2\n"
                                  : "set key off\n");
    if (data != nullptr) absl::StrAppend(&g, RangeCommand(set, *data, panel));
    std::vector<std::string> elements;
    for (const Curve& curve : panel.curves) {
      for (std::string& e : Elements(set, data, curve)) elements.push_back(std::move(e));
    }
    elements.push_back("NaN notitle");  // a panel whose runs have no finite value still draws
    absl::StrAppend(&g, "plot ", absl::StrJoin(elements, ", \\\n     "), "\n");
  }
  absl::StrAppend(&g, "unset multiplot\nunset output\n");
  return g;
}

std::string OutName(const std::string& stem, const std::string& format) {
  return absl::StrCat(stem, ".", format);
}

std::string Terminal(const std::string& format, int height) {
  if (format == "svg") {
    return absl::StrCat("set terminal svg size 1200,", height,
                        " enhanced font 'sans,11' background '#ffffff'");
  }
  return absl::StrCat("set terminal pngcairo size 1200,", height, " enhanced font 'sans,10' linewidth 1");
}

// A line curve for every series that records CSV column `column`.
void AddLines(const FigureSet& set, const std::string& column, Panel& panel) {
  for (std::size_t k = 0; k < set.series.size(); ++k) {
    const int c = Column(set.series[k], column);
    if (c > 0) panel.curves.push_back({Curve::kLine, k, {c}});
  }
}

// For every series that records `name`i: its band `low`i..`high`i (when recorded) under its line.
void AddBandedLines(const FigureSet& set, const std::string& name, const std::string& low,
                    const std::string& high, int i, Panel& panel) {
  for (std::size_t k = 0; k < set.series.size(); ++k) {
    const int lo = Column(set.series[k], absl::StrCat(low, i));
    const int hi = Column(set.series[k], absl::StrCat(high, i));
    if (lo > 0 && hi > 0) panel.curves.push_back({Curve::kBand, k, {lo, hi}});
  }
  AddLines(set, absl::StrCat(name, i), panel);
}

bool AnyColumn(const FigureSet& set, const std::string& column) {
  return std::any_of(set.series.begin(), set.series.end(),
                     [&](const PlotSeries& s) { return Column(s, column) > 0; });
}

// The signals the runs' controllers declare, in first-seen order.
std::vector<const PlotSignal*> ControllerSignals(const FigureSet& set) {
  std::vector<const PlotSignal*> out;
  for (const PlotSeries& series : set.series) {
    for (const PlotSignal& signal : series.signals) {
      if (!signal.from_controller) continue;
      if (std::none_of(out.begin(), out.end(),
                       [&](const PlotSignal* s) { return s->name == signal.name; })) {
        out.push_back(&signal);
      }
    }
  }
  return out;
}

std::string UnitOf(const FigureSet& set, const std::string& name) {
  const PlotSignal* signal = FindSignal(set, name);
  return signal ? signal->unit : "";
}

// The figures per joint and actuator (q with q_d, e, u, u_a, ρ) and ‖e‖, appended to `figures`.
void AddJointFigures(const FigureSet& set, std::vector<FigureSpec>& figures) {
  const int m = set.dof;
  const std::string q_unit = UnitOf(set, "q"), e_unit = UnitOf(set, "e"),
                    u_unit = UnitOf(set, "u"), ua_unit = UnitOf(set, "u_a");
  const std::string band = "band: min/max over each sample's window";
  const std::string clipped =
      set.clip_before > 0 ? absl::StrCat("; scaled from t = ", set.clip_before, " s") : "";

  FigureSpec positions{"joint_positions", "joint positions q and reference q_d per joint", {}};
  FigureSpec error{"tracking_error", "tracking error e = q - q_d per joint", {}};
  FigureSpec input{"control_input",
                   absl::StrCat("control input u per joint (", band, clipped, ")"), {}};
  FigureSpec output{"actuator_output",
                    absl::StrCat("applied input u_a per joint (", band, clipped, ")"), {}};
  FigureSpec rho{"actuator_effectiveness", "actuator effectiveness ρ_i(t) per actuator", {}};
  for (int i = 1; i <= m; ++i) {
    const bool first = i == 1;
    Panel q{Label(absl::StrCat("q_", i), q_unit), {}, false, first};
    for (std::size_t k = 0; k < set.series.size(); ++k) {
      if (const int c = Column(set.series[k], absl::StrCat("q_ref", i)); c > 0) {
        q.curves.push_back({Curve::kReference, k, {c}});
        break;  // one reference: the runs of a figure track the same q_d
      }
    }
    AddLines(set, absl::StrCat("q", i), q);
    Panel e{Label(absl::StrCat("e_", i), e_unit), {}, false, first};
    AddLines(set, absl::StrCat("e", i), e);
    Panel u{Label(absl::StrCat("u_", i), u_unit), {}, false, first, set.clip_before};
    // The envelope band under the line: chattering at the step rate shows at its true width,
    // not aliased by the decimation.
    AddBandedLines(set, "u", "u_min", "u_max", i, u);
    Panel ua{Label(absl::StrCat("u_{a,", i, "}"), ua_unit), {}, false, first, set.clip_before};
    AddBandedLines(set, "u_a", "u_a_min", "u_a_max", i, ua);
    Panel r{Label(absl::StrCat("ρ_", i), UnitOf(set, "rho")), {}, false, first};
    AddLines(set, absl::StrCat("rho", i), r);
    positions.panels.push_back(q);
    error.panels.push_back(e);
    input.panels.push_back(u);
    output.panels.push_back(ua);
    rho.panels.push_back(r);
  }
  if (AnyColumn(set, "q1")) figures.push_back(positions);
  figures.push_back(error);
  figures.push_back(input);
  if (AnyColumn(set, "u_a1")) figures.push_back(output);

  Panel e_norm{Label("‖e‖", e_unit), {}, true, true};
  for (std::size_t k = 0; k < set.series.size(); ++k) {
    Curve norm{Curve::kLine, k, {}};
    for (int i = 1; i <= m; ++i) {
      if (const int c = Column(set.series[k], absl::StrCat("e", i)); c > 0) norm.columns.push_back(c);
    }
    if (!norm.columns.empty()) e_norm.curves.push_back(norm);
  }
  figures.push_back({"error_norm", "tracking error norm ‖e‖ (log scale)", {e_norm}});
  if (AnyColumn(set, "rho1")) figures.push_back(rho);
}

// The controllers' own signals, as their headers declare them: the scalars in one figure, one
// figure per per-joint signal; appended to `figures`.
void AddControllerFigures(const FigureSet& set, std::vector<FigureSpec>& figures) {
  FigureSpec scalars{"adaptive_states", "", {}};
  std::vector<std::string> scalar_names;
  for (const PlotSignal* signal : ControllerSignals(set)) {
    if (!signal->per_joint) {
      Panel panel{Label(Literal(signal->name), signal->unit), {}, false, scalars.panels.empty()};
      AddLines(set, signal->name, panel);
      scalars.panels.push_back(panel);
      scalar_names.push_back(signal->name);
      continue;
    }
    FigureSpec vector{signal->name, absl::StrCat("controller signal ", signal->name, " per joint"),
                      {}};
    for (int i = 1; i <= set.dof; ++i) {
      Panel panel{Label(absl::StrCat(Literal(signal->name), "_", i), signal->unit), {}, false,
                  i == 1};
      AddLines(set, absl::StrCat(signal->name, i), panel);
      vector.panels.push_back(panel);
    }
    figures.push_back(vector);
  }
  if (!scalars.panels.empty()) {
    scalars.title = absl::StrCat("controller states: ", absl::StrJoin(scalar_names, ", "));
    figures.push_back(scalars);
  }
}

std::vector<FigureSpec> Figures(const FigureSet& set) {
  std::vector<FigureSpec> figures;
  AddJointFigures(set, figures);
  AddControllerFigures(set, figures);
  return figures;
}

// The script's parts: what every figure needs, then one block per figure (all its formats).
struct Script {
  std::string preamble;
  std::vector<std::string> blocks;
  std::string Text(std::size_t from = 0) const {
    std::string g = preamble;
    for (std::size_t i = from; i < blocks.size(); ++i) g += blocks[i];
    return g;
  }
};

Script BuildScript(const FigureSet& set, const std::vector<FigureSpec>& figures,
                   const std::vector<SeriesData>* data) {
  Script script;
  std::string& g = script.preamble;
  g = "# armbench figures; redraw from this directory: gnuplot plot.gp\n"
      "set encoding utf8\nset datafile separator ','\nset grid\n"
      "set tics nomirror\nset border 3\n"
      // Fixed margins: every panel's time axis lines up, the legends sit right of the data.
      "set lmargin at screen 0.10\nset rmargin at screen 0.70\n"
      "set clip two\n"
      "fin(x) = (abs(x) < 1e300) ? x : NaN  # a value that is not finite: a gap\n";
  if (set.fault_time) {
    absl::StrAppend(&g, "set arrow 1 from ", *set.fault_time, ", graph 0 to ", *set.fault_time,
                    ", graph 1 nohead dt 2 lw 1.2 lc rgb '#888888' back\n",
                    "set label 1 'fault' at ", *set.fault_time,
                    ", graph 1 offset 0.4,-0.8 tc rgb '#666666' front\n");
  }
  for (const FigureSpec& figure : figures) {
    const int height = static_cast<int>(std::max<std::size_t>(figure.panels.size(), 1) * 240 + 100);
    std::string block;
    for (const std::string& format : set.formats) {
      block += Figure(set, data, figure, Terminal(format, height), OutName(figure.stem, format));
    }
    script.blocks.push_back(block);
  }
  return script;
}

std::vector<SeriesData> LoadData(const FigureSet& set) {
  std::vector<SeriesData> data;
  for (const PlotSeries& series : set.series) {
    data.push_back({ReadCsv(series.csv_path), ReadCsv(series.tail_csv_path)});
  }
  return data;
}

// Runs `gnuplot script_name` with `dir` as its working directory, its output into `log_path`.
// Returns the exit status (-1: not started or killed).
int SpawnGnuplot(const std::string& gnuplot, const std::string& dir, const std::string& script,
                 const std::string& log_path, bool chdir) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  if (chdir) posix_spawn_file_actions_addchdir_np(&actions, dir.c_str());
  std::vector<std::string> args = {gnuplot, script};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, gnuplot.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int wstatus = 0;
  while (::waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// gnuplot's error in its output: the script line it stopped at (0: none found) and the first
// lines of its message (the command shown above the caret, then the message).
struct GnuplotError {
  int line{0};
  std::string message;
};

GnuplotError ParseError(const std::string& log, const std::string& script_name) {
  GnuplotError error;
  const std::vector<std::string> lines = absl::StrSplit(log, '\n');
  const std::regex at(absl::StrCat("^\"", script_name, "\" line ([0-9]+): (.*)$"));
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::smatch match;
    if (!std::regex_match(lines[i], match, at)) continue;
    if (absl::StartsWith(match[2].str(), "warning:")) continue;
    error.line = std::stoi(match[1].str());
    std::vector<std::string> text = {match[2].str()};
    for (std::size_t j = i + 1; j < lines.size() && j < i + 3; ++j) {
      if (!absl::StripAsciiWhitespace(lines[j]).empty()) text.push_back(lines[j]);
    }
    error.message = absl::StrJoin(text, " / ");
  }
  if (error.message.empty()) {
    // Not a script error (a crash, a missing terminal): its first lines as they are.
    std::vector<std::string> text;
    for (const std::string& l : lines) {
      if (!absl::StripAsciiWhitespace(l).empty() && text.size() < 3) text.push_back(l);
    }
    error.message = text.empty() ? "no output" : absl::StrJoin(text, " / ");
  }
  return error;
}

int CountLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

}  // namespace

absl::StatusOr<std::vector<std::string>> ParseFigureFormats(const std::string& list,
                                                            const std::string& flag) {
  std::vector<std::string> formats;
  const std::string known = absl::StrJoin(kFigureFormats, ", ");
  for (absl::string_view part : absl::StrSplit(list, ',')) {
    const std::string format = absl::AsciiStrToLower(absl::StripAsciiWhitespace(part));
    if (format.empty()) continue;
    if (std::find(std::begin(kFigureFormats), std::end(kFigureFormats), format) ==
        std::end(kFigureFormats)) {
      return absl::InvalidArgumentError(
          absl::StrCat(flag, ": unknown figure format '", format, "' (known: ", known, ")"));
    }
    if (std::find(formats.begin(), formats.end(), format) == formats.end()) formats.push_back(format);
  }
  if (formats.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(flag, ": give at least one of ", known));
  }
  return formats;
}

std::string GnuplotQuoted(const std::string& text) {
  return absl::StrCat("'", absl::StrReplaceAll(text, {{"'", "''"}}), "'");
}

std::string FindGnuplot() {
  if (const char* env = std::getenv("ARMBENCH_GNUPLOT")) {
    const std::string path = env;
    return !path.empty() && ::access(path.c_str(), X_OK) == 0 ? path : "";
  }
  const char* path_env = std::getenv("PATH");
  for (absl::string_view dir : absl::StrSplit(path_env ? path_env : "/usr/bin:/bin", ':')) {
    if (dir.empty()) continue;
    const std::string candidate = absl::StrCat(dir, "/gnuplot");
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return "";
}

std::vector<std::string> FigureStems(const FigureSet& set) {
  std::vector<std::string> stems;
  for (const FigureSpec& f : Figures(set)) stems.push_back(f.stem);
  return stems;
}

std::string GnuplotScript(const FigureSet& set) {
  const std::vector<SeriesData> data = LoadData(set);
  return BuildScript(set, Figures(set), &data).Text();
}

absl::Status RunGnuplot(const std::string& out_dir, const std::string& script_name,
                        const std::string& script_text) {
  const std::string gnuplot = FindGnuplot();
  if (gnuplot.empty()) return absl::NotFoundError("gnuplot not found");
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  const std::string script_path = (fs::path(out_dir) / script_name).string();
  const std::string log_path = (fs::path(out_dir) / "gnuplot.log").string();
  {
    std::ofstream script(script_path, std::ios::trunc);
    script << script_text;
    if (!script) return absl::PermissionDeniedError(absl::StrCat(script_path, ": cannot write"));
  }
  const int rc = SpawnGnuplot(gnuplot, out_dir, fs::absolute(script_path, ec).string(), log_path,
                              /*chdir=*/true);
  if (rc != 0) {
    return absl::InternalError(absl::StrCat(
        "gnuplot failed: ", ParseError(ReadAll(log_path), script_path).message, " (see ",
        log_path, ")"));
  }
  if (fs::file_size(log_path, ec) == 0) fs::remove(log_path, ec);
  return absl::OkStatus();
}

absl::StatusOr<FiguresWritten> WriteFigures(const FigureSet& set) {
  const std::string gnuplot = FindGnuplot();
  if (gnuplot.empty()) return absl::NotFoundError("gnuplot not found");
  std::error_code ec;
  fs::create_directories(set.out_dir, ec);
  const std::string dir = fs::absolute(set.out_dir, ec).string();
  const std::vector<FigureSpec> figures = Figures(set);
  const std::vector<SeriesData> data = LoadData(set);
  const Script script = BuildScript(set, figures, &data);
  const std::string script_path = (fs::path(dir) / "plot.gp").string();
  const std::string log_path = (fs::path(dir) / "gnuplot.log").string();
  const auto write = [](const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::trunc);
    out << text;
    return static_cast<bool>(out);
  };
  if (!write(script_path, script.Text())) {
    return absl::PermissionDeniedError(absl::StrCat(script_path, ": cannot write"));
  }
  FiguresWritten written;
  std::vector<bool> failed(figures.size(), false);
  std::string log;
  // gnuplot stops at a script's first error: the figure it was drawing is named with the error,
  // its partial files removed, and the figures after it drawn by a script of the rest.
  const std::string rest_name = ".plot_rest.gp";
  std::size_t from = 0;
  std::string name = "plot.gp";
  while (true) {
    const int rc = SpawnGnuplot(gnuplot, dir, name, log_path, /*chdir=*/true);
    const std::string this_log = ReadAll(log_path);
    log += this_log;
    if (rc == 0) break;
    const GnuplotError error = ParseError(this_log, name);
    // The figure whose block holds the line.
    std::size_t index = figures.size();
    int line = CountLines(script.preamble);
    for (std::size_t i = from; i < figures.size() && error.line > 0; ++i) {
      const int end = line + CountLines(script.blocks[i]);
      if (error.line > line && error.line <= end) {
        index = i;
        break;
      }
      line = end;
    }
    if (index == figures.size()) {
      written.failures.push_back(absl::StrCat("plot.gp: gnuplot: ", error.message));
      for (std::size_t i = from; i < figures.size(); ++i) failed[i] = true;
      break;
    }
    std::vector<std::string> files;
    for (const std::string& format : set.formats) {
      files.push_back(OutName(figures[index].stem, format));
      fs::remove(fs::path(dir) / files.back(), ec);  // no blank or partial figure
    }
    written.failures.push_back(absl::StrCat(figures[index].stem, " (", absl::StrJoin(files, ", "),
                                            "): gnuplot: ", error.message));
    failed[index] = true;
    from = index + 1;
    if (from >= figures.size()) break;
    name = rest_name;
    if (!write((fs::path(dir) / rest_name).string(), script.Text(from))) break;
  }
  fs::remove(fs::path(dir) / rest_name, ec);
  if (log.empty()) {
    fs::remove(log_path, ec);
  } else {
    write(log_path, log);
  }
  for (std::size_t i = 0; i < figures.size(); ++i) {
    if (failed[i]) continue;
    for (const std::string& format : set.formats) {
      const fs::path path = fs::path(set.out_dir) / OutName(figures[i].stem, format);
      if (fs::exists(path, ec)) written.files.push_back(path.string());
    }
  }
  return written;
}

}  // namespace armbench::client
