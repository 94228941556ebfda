#include "client/figures/plots.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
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
#include <thread>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/str_split.h"
#include "sim/m4.h"
#include "sim/palette.h"

extern char** environ;

namespace armbench::client {
namespace {

using sim::GnuplotStyle;
using sim::kReferenceColor;
using sim::kReferenceDash;
using sim::LawStyle;
using sim::M4BandRows;
using sim::M4Rows;
using sim::PixelColumns;
using sim::StyleOf;

namespace fs = std::filesystem;

// The PNG's resolution, and the columns its curves are reduced at: a quarter pixel wide. M4 is
// exact for lines one pixel wide; ours are 2.3 pixels wide and antialiased, so a step or the
// edge of chattering drawn from whole-pixel columns differs in its edge pixels' shade (0.1-0.4%
// of a figure's pixels), from quarter-pixel columns in 0.03% (plots_test.cc's pixel test).
constexpr double kPngDpi = 150;
constexpr double kPngReductionDpi = 4 * kPngDpi;
// The vector formats' curves are reduced at their own grid (an SVG's user unit and a PDF's point
// are 1/72 in), so that an SVG of 20,000 samples a run stays under 300 KB.
constexpr double kVectorDpi = 72;
// A run that diverges within this fraction of the horizon gets the divergence figure.
constexpr double kEarlyDivergence = 0.01;



}  // namespace

std::string LatexEscaped(const std::string& text) {
  return absl::StrReplaceAll(text, {{"\\", "\\textbackslash{}"},
                                    {"_", "\\_"},
                                    {"%", "\\%"},
                                    {"&", "\\&"},
                                    {"#", "\\#"},
                                    {"$", "\\$"},
                                    {"{", "\\{"},
                                    {"}", "\\}"},
                                    {"^", "\\^{}"},
                                    {"~", "\\~{}"},
                                    {"θ̂", "$\\hat{\\theta}$"},
                                    {"ζ", "$\\zeta$"},
                                    {"ħ", "$\\hbar$"},
                                    {"ρ", "$\\rho$"},
                                    {"q̇", "$\\dot{q}$"},
                                    {"·", "$\\cdot$"},
                                    {"²", "$^2$"},
                                    {"³", "$^3$"},
                                    {"−", "$-$"},
                                    {"‖", "$\\|$"}});
}

namespace {

// A text in both of the figures' markups: gnuplot's enhanced text (UTF-8, _{} subscripts) for
// png, svg and pdf, and LaTeX for tex.
struct Text {
  std::string enhanced;
  std::string latex;
  const std::string& In(bool latex_format) const { return latex_format ? latex : enhanced; }
};

// The paper's symbol of a signal (its name in the CSV), and the subscript it carries already.
struct SignalSymbol {
  absl::string_view name;
  absl::string_view text;   // UTF-8
  absl::string_view latex;  // math mode
  absl::string_view subscript;
};

constexpr SignalSymbol kSymbols[] = {
    {"q", "q", "q", ""},          {"dq", "q̇", "\\dot{q}", ""},
    {"q_ref", "q", "q", "d"},     {"e", "e", "e", ""},
    {"u", "u", "u", ""},          {"u_a", "u", "u", "a"},
    {"rho", "ρ", "\\rho", ""},    {"s", "s", "s", ""},
    {"zeta", "ζ", "\\zeta", ""},  {"theta_hat", "θ̂", "\\hat{\\theta}", ""},
    {"hbar", "ħ(ζ)", "\\hbar(\\zeta)", ""},
};

// The symbol of signal `name`, its joint `index` (0: a scalar) subscripted: q_{1}, u_{a,2}, ζ;
// a name without a symbol is written as it is (theta_hat, not theta subscript h).
Text Symbol(const std::string& name, int index = 0) {
  const auto* it = std::find_if(std::begin(kSymbols), std::end(kSymbols),
                                [&](const SignalSymbol& s) { return s.name == name; });
  std::string subscript = it == std::end(kSymbols) ? "" : std::string(it->subscript);
  if (index > 0) absl::StrAppend(&subscript, subscript.empty() ? "" : ",", index);
  if (it == std::end(kSymbols)) {
    const std::string literal = absl::StrReplaceAll(name, {{"_", "\\_"}});
    const std::string latex_literal = absl::StrCat("\\texttt{", LatexEscaped(name), "}");
    if (index == 0) return {literal, latex_literal};
    return {absl::StrCat(literal, "_{", index, "}"),
            absl::StrCat(latex_literal, "$_{", index, "}$")};
  }
  const std::string sub = subscript.empty() ? "" : absl::StrCat("_{", subscript, "}");
  return {absl::StrCat(it->text, sub), absl::StrCat("$", it->latex, sub, "$")};
}

// The symbol of signal `name` as plain UTF-8 text (a title): ζ, θ̂, w_x.
std::string PlainSymbol(const std::string& name) {
  const auto* it = std::find_if(std::begin(kSymbols), std::end(kSymbols),
                                [&](const SignalSymbol& s) { return s.name == name; });
  return it == std::end(kSymbols) || !it->subscript.empty() ? name : std::string(it->text);
}

// "symbol [unit]", or the symbol alone when dimensionless.
Text Label(const Text& symbol, const std::string& unit) {
  if (unit.empty()) return symbol;
  return {absl::StrCat(symbol.enhanced, " [", unit, "]"),
          absl::StrCat(symbol.latex, " [", LatexEscaped(unit), "]")};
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

// A series with fewer rows than this is drawn with points too (a line of one sample is nothing).
constexpr std::size_t kFewRows = 30;

// --- The CSVs' values -------------------------------------------------------------------------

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
  Text ylabel;
  std::vector<Curve> curves;
  bool log_y{false};
  double clip_before{0};  // > 0: the scale is set by t >= clip_before (see FigureSet)
  bool diverged_sets_scale{false};  // the divergence figure: every value sets the scale
};

// A small plot over the upper right of a panel, on a time span of its own: the first moments of
// a run that diverged early, a few pixels of the panel's axis.
struct Inset {
  std::size_t host{0};  // the panel it covers part of
  Panel panel;
  double t0{0}, t1{1};  // its time axis [s]
};

struct FigureSpec {
  std::string stem;
  std::string title;
  std::vector<Panel> panels;
  std::optional<std::pair<double, double>> time_range;  // set: its own (the divergence figure)
  std::optional<Inset> inset;
  double panel_scale{1};  // the panels' height in standard panel heights (room for an inset)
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

// The values of `curve` in every row of `data` (`which`: a band's edge).
std::vector<double> CurveValues(const Curve& curve, const CsvData& data, std::size_t which) {
  std::vector<double> values(data.rows);
  for (std::size_t row = 0; row < data.rows; ++row) values[row] = CurveValue(curve, data, row, which);
  return values;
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
// their time set it, then all their samples, then their tails. Only the samples in [t0, t1] (the
// time axis) count. A fixed range: gnuplot never autoscales onto no points.
struct YRange {
  double lo{0}, hi{1};
};
YRange PanelRange(const FigureSet& set, const std::vector<SeriesData>& data, const Panel& panel,
                  double t0, double t1) {
  Extent healthy, diverged_main, rest;
  for (const Curve& curve : panel.curves) {
    const PlotSeries& series = set.series[curve.series];
    const SeriesData& d = data[curve.series];
    const bool clip = panel.clip_before > 0 && series.end_time >= 2 * panel.clip_before;
    const std::size_t values = curve.kind == Curve::kBand ? 2 : 1;
    const auto add = [&](const CsvData& csv, bool is_tail) {
      for (std::size_t row = 0; row < csv.rows; ++row) {
        const double t = csv.columns.empty() ? 0 : csv.columns[0][row];
        if (!(t >= t0 && t <= t1)) continue;
        for (std::size_t w = 0; w < values; ++w) {
          double v = CurveValue(curve, csv, row, w);
          if (!std::isfinite(v)) continue;
          if (panel.log_y) {
            if (!(v > 0)) continue;
            v = std::log10(v);
          }
          // A diverged run's last tenth is where it blows up: not part of the scale.
          const bool blow_up = series.diverged && series.end_time > 0 && t > 0.9 * series.end_time;
          if (panel.diverged_sets_scale) {
            healthy.Add(v);
          } else if (is_tail || blow_up || (clip && !(t >= panel.clip_before))) {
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
  if (panel.log_y) return {std::pow(10.0, lo), std::pow(10.0, hi)};
  return {lo, hi};
}

// The y range, and on a linear axis tics 1, 2 or 5 times a power of ten apart, 3 to 6 of them (a
// short panel labelled every 0.002 had its tics' labels run into each other).
// A linear axis' tic step over [lo, hi]: 1, 2 or 5 times a power of ten, 3 to 6 tics (0: none
// fits, gnuplot's own).
double TicStep(double lo, double hi, double tics = 4) {
  const double span = hi - lo;
  if (!(span > 0) || !std::isfinite(span)) return 0;
  const double raw = span / tics;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * power >= raw) {
      step = m * power;
      break;
    }
  }
  return step;
}

std::string RangeCommand(const YRange& range, bool log_y) {
  std::string g = absl::StrCat("set yrange [", range.lo, ":", range.hi, "]\n");
  if (log_y && range.lo > 0 && range.hi < 10 * range.lo) {
    // Less than a decade: gnuplot would put its major tics at the decades, none in range; these
    // are 1, 2 or 5 times a power of ten apart, as on a linear axis.
    const double step = TicStep(range.lo, range.hi, 3);
    std::vector<std::string> tics;
    for (double v = std::ceil(range.lo / step) * step; v <= range.hi && step > 0; v += step) {
      tics.push_back(absl::StrFormat("%.6g", v));
    }
    if (!tics.empty()) return absl::StrCat(g, "set ytics (", absl::StrJoin(tics, ", "), ")\n");
  }
  const double step = log_y ? 0 : TicStep(range.lo, range.hi);
  if (!(step > 0)) return g + "set ytics autofreq\n";
  return absl::StrCat(g, "set ytics ", step, "\n");
}

// The end of the time axis: the longest run's last sample (its tail's included).
double TimeEnd(const FigureSet& set, const std::vector<SeriesData>& data) {
  double end = 0;
  for (std::size_t k = 0; k < set.series.size(); ++k) {
    end = std::max(end, set.series[k].end_time);
    if (k >= data.size()) continue;
    for (const CsvData* csv : {&data[k].main, &data[k].tail}) {
      if (csv->columns.empty()) continue;
      for (double t : csv->columns[0]) {
        if (std::isfinite(t)) end = std::max(end, t);
      }
    }
  }
  return end > 0 ? end : 1.0;
}

// --- Which figures ----------------------------------------------------------------------------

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

// For every series: the norm ‖·‖₂ of its columns `name`1..m.
void AddNorms(const FigureSet& set, const std::string& name, Panel& panel) {
  for (std::size_t k = 0; k < set.series.size(); ++k) {
    Curve norm{Curve::kLine, k, {}};
    for (int i = 1; i <= set.dof; ++i) {
      if (const int c = Column(set.series[k], absl::StrCat(name, i)); c > 0) norm.columns.push_back(c);
    }
    if (!norm.columns.empty()) panel.curves.push_back(norm);
  }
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

// The runs that diverged within the first 1% of the horizon (a few pixels of a full-horizon
// axis): their labels, and where the last of them ends [s] (0: none).
struct EarlyDivergence {
  std::vector<std::string> labels;
  double end{0};
};
EarlyDivergence EarlyDivergenceOf(const FigureSet& set) {
  double horizon = set.duration;
  for (const PlotSeries& s : set.series) horizon = std::max(horizon, s.end_time);
  EarlyDivergence out;
  for (const PlotSeries& s : set.series) {
    if (s.diverged && s.end_time < kEarlyDivergence * horizon) {
      out.end = std::max(out.end, s.end_time);
      out.labels.push_back(s.label);
    }
  }
  if (!(out.end > 0)) out.labels.clear();
  return out;
}

// "‖name‖ [unit]" in both markups.
Text NormLabel(const std::string& name, const std::string& unit) {
  const std::string u = unit.empty() ? "" : absl::StrCat(" [", unit, "]");
  const std::string latex_u = unit.empty() ? "" : absl::StrCat(" [", LatexEscaped(unit), "]");
  return {absl::StrCat("‖", name, "‖", u), absl::StrCat("$\\|", name, "\\|$", latex_u)};
}

// The figures per joint and actuator (q with q_d, e, u, u_a, ρ) and ‖e‖, appended to `figures`.
void AddJointFigures(const FigureSet& set, std::vector<FigureSpec>& figures) {
  const int m = set.dof;
  const std::string q_unit = UnitOf(set, "q"), e_unit = UnitOf(set, "e"),
                    u_unit = UnitOf(set, "u"), ua_unit = UnitOf(set, "u_a");
  const std::string band = "band: min/max over each sample's window";
  const std::string clipped =
      set.clip_before > 0 ? absl::StrCat("; scaled from t = ", set.clip_before, " s") : "";

  FigureSpec positions{"joint_positions", "joint positions q and reference q_d per joint", {}, {}, {}, 1};
  FigureSpec error{"tracking_error", "tracking error e = q − q_d per joint", {}, {}, {}, 1};
  FigureSpec input{"control_input",
                   absl::StrCat("control input u per joint (", band, clipped, ")"), {}, {}, {}, 1};
  FigureSpec output{"actuator_output",
                    absl::StrCat("applied input u_a per joint (", band, clipped, ")"), {}, {}, {}, 1};
  FigureSpec rho{"actuator_effectiveness", "actuator effectiveness ρ_i(t) per actuator", {}, {}, {}, 1};
  for (int i = 1; i <= m; ++i) {
    Panel q{Label(Symbol("q", i), q_unit), {}};
    AddLines(set, absl::StrCat("q", i), q);
    // q_d over the runs (drawn last): one reference, the runs of a figure track the same q_d.
    for (std::size_t k = 0; k < set.series.size(); ++k) {
      if (const int c = Column(set.series[k], absl::StrCat("q_ref", i)); c > 0) {
        q.curves.push_back({Curve::kReference, k, {c}});
        break;
      }
    }
    Panel e{Label(Symbol("e", i), e_unit), {}};
    AddLines(set, absl::StrCat("e", i), e);
    Panel u{Label(Symbol("u", i), u_unit), {}, false, set.clip_before};
    // The envelope band under the line: chattering at the step rate shows at its true width,
    // not aliased by the decimation.
    AddBandedLines(set, "u", "u_min", "u_max", i, u);
    Panel ua{Label(Symbol("u_a", i), ua_unit), {}, false, set.clip_before};
    AddBandedLines(set, "u_a", "u_a_min", "u_a_max", i, ua);
    Panel r{Label(Symbol("rho", i), UnitOf(set, "rho")), {}};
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

  Panel e_norm{NormLabel("e", e_unit), {}, true};
  AddNorms(set, "e", e_norm);
  FigureSpec norm{"error_norm", "tracking error norm ‖e‖ (log scale)", {e_norm}, {}, {}, 1};
  // A run that diverged within the first 1% of the horizon is a few pixels of this axis: an
  // inset over the panel's upper right draws ‖e‖ of every run over its time span (a quarter
  // more), scaled by every value, so that the blow-up is seen where the overview is read. A
  // --window zooms already: no inset then.
  const EarlyDivergence early = EarlyDivergenceOf(set);
  if (!early.labels.empty() && !set.window) {
    Inset inset{0, e_norm, 0.0, 1.25 * early.end};
    inset.panel.diverged_sets_scale = true;
    norm.inset = inset;
    norm.panel_scale = 2;
    // The legend says which run diverged and when; the title, what the inset spans.
    norm.title = absl::StrFormat("%s; inset: t ≤ %.3g s", norm.title, inset.t1);
  }
  figures.push_back(norm);
  if (AnyColumn(set, "rho1")) figures.push_back(rho);
}

// The controllers' own signals, as their headers declare them: the scalars in one figure, one
// figure per per-joint signal; appended to `figures`.
void AddControllerFigures(const FigureSet& set, std::vector<FigureSpec>& figures) {
  FigureSpec scalars{"adaptive_states", "", {}, {}, {}, 1};
  std::vector<std::string> scalar_names;
  for (const PlotSignal* signal : ControllerSignals(set)) {
    if (!signal->per_joint) {
      Panel panel{Label(Symbol(signal->name), signal->unit), {}};
      AddLines(set, signal->name, panel);
      scalars.panels.push_back(panel);
      scalar_names.push_back(PlainSymbol(signal->name));
      continue;
    }
    FigureSpec vector{signal->name,
                      absl::StrCat("controller signal ", PlainSymbol(signal->name), " per joint"),
                      {}, {}, {}, 1};
    for (int i = 1; i <= set.dof; ++i) {
      Panel panel{Label(Symbol(signal->name, i), signal->unit), {}};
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

// A run that diverged within the first 1% of the horizon is a few pixels of a full-horizon axis:
// its own figure draws ‖e‖ and ‖u‖ of every run over its time span (a quarter more), on log
// axes scaled by every value, so that the blow-up is seen.
void AddDivergenceFigure(const FigureSet& set, std::vector<FigureSpec>& figures) {
  const EarlyDivergence early = EarlyDivergenceOf(set);
  if (early.labels.empty()) return;
  Panel e{NormLabel("e", UnitOf(set, "e")), {}, true};
  e.diverged_sets_scale = true;
  AddNorms(set, "e", e);
  Panel u{NormLabel("u", UnitOf(set, "u")), {}, true};
  u.diverged_sets_scale = true;
  AddNorms(set, "u", u);
  figures.push_back({"divergence",
                     absl::StrCat("the divergence of ", absl::StrJoin(early.labels, ", "),
                                  " (log scales)"),
                     {e, u},
                     std::make_pair(0.0, 1.25 * early.end),
                     {},
                     1});
}

std::vector<FigureSpec> Figures(const FigureSet& set) {
  std::vector<FigureSpec> figures;
  AddJointFigures(set, figures);
  AddControllerFigures(set, figures);
  AddDivergenceFigure(set, figures);
  return figures;
}

// --- Layout -----------------------------------------------------------------------------------

// A figure's geometry in inches, the same in every format (the margins are set at screen
// fractions of it, so the plot area's pixel columns follow from the size alone).
struct Layout {
  double width{0}, height{0};
  double font_pt{9};
  double left{0}, right{0};
  std::vector<std::pair<double, double>> panels;  // each panel's top and bottom, from the top
  double legend_top{0};                           // from the top
  int legend_rows{1};
  std::string title;  // wrapped
  // An inset's plot area (from the top and the left) and the white box under it and its labels.
  struct Box {
    double left{0}, right{0}, top{0}, bottom{0};
  };
  Box inset, inset_background;
  double PlotWidth() const { return width - left - right; }
};

double LineHeight(double pt) { return 1.3 * pt / 72.0; }
// An estimate of a sans-serif text's width as gnuplot reckons it: 0.6 em per character.
double TextWidth(std::size_t chars, double pt) { return 0.6 * pt / 72.0 * static_cast<double>(chars); }

Layout LayoutOf(const FigureSet& set, const FigureSpec& figure, std::size_t legend_entries,
                std::size_t longest_entry) {
  Layout l;
  l.width = set.size.width_in;
  const bool narrow = l.width < 5;
  l.font_pt = narrow ? 7 : 8;
  const double line = LineHeight(l.font_pt);
  l.left = line + TextWidth(8, l.font_pt) + 0.1;
  l.right = 0.15;
  const std::size_t chars = static_cast<std::size_t>(l.width / (0.5 * l.font_pt / 72.0));
  l.title = WrapAtCommas(set.title, chars) + "\n" + figure.title;
  const double title_h = line * static_cast<double>(1 + std::count(l.title.begin(), l.title.end(), '\n')) + 0.08;
  // The legend: one band above the panels, as many entries a row as fit the plot's width (each
  // column as wide as the longest entry, its line sample and gaps 4.5 characters).
  const double entry = TextWidth(longest_entry + 5, l.font_pt);
  const std::size_t columns = std::max<std::size_t>(1, static_cast<std::size_t>(l.PlotWidth() / entry));
  const std::size_t rows = std::max<std::size_t>(1, (legend_entries + columns - 1) / columns);
  l.legend_rows = static_cast<int>(rows);
  const double legend_h = static_cast<double>(rows) * line * 1.1 + 0.05;
  const double fault_h = set.fault_time ? line : 0.04;  // the fault's label above the first panel
  const double bottom = 2.4 * line + 0.1;
  const double gap = 0.1;
  const std::size_t n = std::max<std::size_t>(figure.panels.size(), 1);
  l.legend_top = 0.04 + title_h;
  const double first_top = l.legend_top + legend_h + fault_h;
  double panel_h = (narrow ? 1.0 : 1.3) * figure.panel_scale;
  if (set.size.height_in > 0) {
    panel_h = std::max(0.3, (set.size.height_in - first_top - bottom - gap * static_cast<double>(n - 1)) /
                                static_cast<double>(n));
  }
  double top = first_top;
  for (std::size_t p = 0; p < n; ++p) {
    l.panels.emplace_back(top, top + panel_h);
    top += panel_h + gap;
  }
  l.height = set.size.height_in > 0 ? std::max(set.size.height_in, top - gap + bottom) : top - gap + bottom;
  if (figure.inset) {
    // The upper right of its panel, 40% of the plot's width and half the panel's height, its
    // tic labels (left and below) on the box that hides the panel's curves under it.
    const auto [host_top, host_bottom] = l.panels[std::min(figure.inset->host, n - 1)];
    const double h = host_bottom - host_top;
    l.inset.right = l.width - l.right - 0.06;
    l.inset.left = l.inset.right - 0.4 * l.PlotWidth();
    l.inset.top = host_top + 0.08;
    l.inset.bottom = l.inset.top + 0.5 * h;
    l.inset_background = {l.inset.left - TextWidth(6, l.font_pt) - 0.04, l.inset.right + 0.04,
                          l.inset.top - 0.04, l.inset.bottom + 1.3 * line};
  }
  return l;
}

// Every format's terminal: PNG at kPngDpi (fonts and lines scaled to keep their size in points),
// the others at the size in inches.
std::string Terminal(const std::string& format, const Layout& l) {
  const double scale = kPngDpi / 72.0;
  if (format == "png") {
    return absl::StrFormat(
        "set terminal pngcairo size %d,%d enhanced font 'sans,%g' fontscale %g linewidth %g "
        "background '#ffffff'",
        static_cast<int>(std::lround(l.width * kPngDpi)), static_cast<int>(std::lround(l.height * kPngDpi)),
        l.font_pt, scale, scale);
  }
  if (format == "svg") {
    return absl::StrFormat("set terminal svg size %d,%d enhanced font 'sans,%g' background '#ffffff'",
                           static_cast<int>(std::lround(l.width * 72)),
                           static_cast<int>(std::lround(l.height * 72)), l.font_pt);
  }
  if (format == "pdf") {
    return absl::StrFormat("set terminal pdfcairo size %gin,%gin enhanced font 'sans,%g'", l.width,
                           l.height, l.font_pt);
  }
  return absl::StrFormat("set terminal cairolatex pdf input colortext size %gin,%gin font ',%g'",
                         l.width, l.height, l.font_pt);
}

// The resolution a format's curves are reduced at [pixels per inch].
double DpiOf(const std::string& format) { return format == "png" ? kPngReductionDpi : kVectorDpi; }

// The name of a figure's data file at `dpi`.
std::string DataName(const std::string& stem, double dpi) {
  return absl::StrCat("plot/", stem, "_", static_cast<int>(dpi), "dpi.dat");
}

// --- Data and scripts -------------------------------------------------------------------------

// The legend's entries of a figure: the series its panels draw lines of, in order.
std::vector<std::size_t> LegendSeries(const FigureSpec& figure) {
  std::set<std::size_t> seen;
  for (const Panel& p : figure.panels) {
    for (const Curve& c : p.curves) {
      if (c.kind == Curve::kLine) seen.insert(c.series);
    }
  }
  return {seen.begin(), seen.end()};
}

bool HasReference(const FigureSpec& figure) {
  for (const Panel& p : figure.panels) {
    for (const Curve& c : p.curves) {
      if (c.kind == Curve::kReference) return true;
    }
  }
  return false;
}

// Each series' style: its law's, a further run of the same law in a variant's dash.
std::vector<LawStyle> SeriesStyles(const FigureSet& set) {
  std::vector<LawStyle> styles;
  std::map<std::string, int> runs_of_law;
  for (const PlotSeries& s : set.series) styles.push_back(StyleOf(s.law, runs_of_law[s.law]++));
  return styles;
}

// Line widths in points.
constexpr double kRunWidth = 1.1;
constexpr double kReferenceWidth = 0.9;

// A figure's data file: one block (gnuplot's `index`) per curve and part (its samples, a diverged
// run's tail), rows "t value" or "t low high", the M4 rows of the curve on the figure's columns.
struct FigureData {
  std::string text;
  std::vector<YRange> ranges;  // per panel
  // Per panel, per curve: the blocks of its samples and its tail (-1: none).
  std::vector<std::vector<std::pair<int, int>>> blocks;
  std::size_t points{0};
};

// A band is drawn under its run's line: where it is narrower than the line's half width it is
// hidden by the line, and left out (a gap in the band) rather than written. The rows next to a
// visible stretch stay, so that its polygon ends where the data does.
void HideCoveredBand(std::vector<double>& low, std::vector<double>& high, double narrower_than) {
  const std::size_t n = low.size();
  std::vector<bool> visible(n);
  for (std::size_t i = 0; i < n; ++i) visible[i] = !(high[i] - low[i] < narrower_than);
  for (std::size_t i = 0; i < n; ++i) {
    const bool near = visible[i] || (i > 0 && visible[i - 1]) || (i + 1 < n && visible[i + 1]);
    if (!near) low[i] = high[i] = std::numeric_limits<double>::quiet_NaN();
  }
}

FigureData WriteData(const FigureSet& set, const std::vector<SeriesData>& data,
                     const FigureSpec& figure, const Layout& layout, double dpi, double t0,
                     double t1) {
  FigureData out;
  PixelColumns area{t0, t1, std::max(1, static_cast<int>(std::lround(layout.PlotWidth() * dpi)))};
  int next = 0;
  double hidden_below = 0;  // the current panel's half line width in its y unit (linear axes)
  const auto block = [&](const Curve& curve, const CsvData& csv) -> int {
    if (csv.rows == 0 || csv.columns.empty()) return -1;
    const std::vector<double>& t = csv.columns[0];
    const std::size_t edges = curve.kind == Curve::kBand ? 2 : 1;
    std::vector<std::vector<double>> values;
    for (std::size_t w = 0; w < edges; ++w) values.push_back(CurveValues(curve, csv, w));
    if (curve.kind == Curve::kBand && set.reduce && hidden_below > 0) {
      HideCoveredBand(values[0], values[1], hidden_below);
    }
    std::vector<std::size_t> rows = edges == 2 ? M4BandRows(t, values[0], values[1], area)
                                               : M4Rows(t, values[0], area);
    if (!set.reduce) {
      rows.resize(csv.rows);
      for (std::size_t i = 0; i < csv.rows; ++i) rows[i] = i;
    }
    if (next > 0) out.text += "\n\n";
    for (std::size_t row : rows) {
      absl::StrAppend(&out.text, absl::StrFormat("%.10g", t[row]));
      for (const std::vector<double>& v : values) {
        if (std::isfinite(v[row])) {
          absl::StrAppend(&out.text, absl::StrFormat(" %.9g", v[row]));
        } else {
          absl::StrAppend(&out.text, " NaN");
        }
      }
      out.text += "\n";
    }
    out.points += rows.size() * edges;
    return next++;
  };
  // The panels, then the inset (ranges and blocks at index panels.size()) on its own columns.
  const std::size_t drawn = figure.panels.size() + (figure.inset ? 1 : 0);
  for (std::size_t p = 0; p < drawn; ++p) {
    const bool inset = p == figure.panels.size();
    const Panel& panel = inset ? figure.inset->panel : figure.panels[p];
    if (inset) {
      area = {figure.inset->t0, figure.inset->t1,
              std::max(1, static_cast<int>(std::lround((layout.inset.right - layout.inset.left) * dpi)))};
    }
    out.ranges.push_back(PanelRange(set, data, panel, area.t0, area.t1));
    const double panel_px = (inset ? layout.inset.bottom - layout.inset.top
                                   : layout.panels[p].second - layout.panels[p].first) *
                            dpi;
    hidden_below = panel.log_y ? 0
                               : 0.5 * kRunWidth / 72.0 * dpi * (out.ranges.back().hi - out.ranges.back().lo) /
                                     std::max(panel_px, 1.0);
    std::vector<std::pair<int, int>> panel_blocks;
    for (const Curve& curve : panel.curves) {
      const SeriesData& d = data[curve.series];
      const int main = block(curve, d.main);
      const int tail = curve.kind == Curve::kReference ? -1 : block(curve, d.tail);
      panel_blocks.emplace_back(main, tail);
    }
    out.blocks.push_back(std::move(panel_blocks));
  }
  if (next == 0) out.text = "0 NaN\n";  // gnuplot refuses an empty file
  return out;
}


// A panel's y scale and its tic labels: powers of ten on a log axis that spans a decade or more;
// on a shorter one (‖e‖ from 0.22 to 0.79) gnuplot's tics fall between the decades, labelled as
// numbers (a power-of-ten format would leave them blank).
std::string YScale(bool log_y, const YRange& range, bool latex) {
  if (!log_y) return "unset logscale y\nset format y '% g'\n";
  if (!(range.hi >= 10 * range.lo)) return "set logscale y\nset format y '% .2g'\n";
  return latex ? "set logscale y\nset format y '$10^{%L}$'\n" : "set logscale y\nset format y '10^{%L}'\n";
}

// The fault time's dashed line through a panel (none without a fault).
std::string FaultMark(const FigureSet& set) {
  if (!set.fault_time) return "";
  return absl::StrCat("set arrow 1 from ", *set.fault_time, ", graph 0 to ", *set.fault_time,
                      ", graph 1 nohead dt (4,3) lw 0.8 lc rgb '#777777' back\n");
}

std::string Quoted(const std::string& text, bool latex) {
  return GnuplotQuoted(latex ? LatexEscaped(text) : text);
}

// One figure in one format: the panels stacked on one time axis (its labels on the bottom
// panel), one legend above them, the fault's label above the first panel.
std::string FigureCommands(const FigureSet& set, const std::vector<SeriesData>& data,
                           const FigureSpec& figure, const FigureData& figure_data,
                           const std::string& data_file, const Layout& l,
                           const std::string& format, double t0, double t1) {
  const bool latex = format == "tex";
  const std::vector<LawStyle> styles = SeriesStyles(set);
  std::string g;
  absl::StrAppend(&g, Terminal(format, l), "\n");
  absl::StrAppend(&g, "set output ", GnuplotQuoted(FigureFileName(figure.stem, format)), "\n");
  absl::StrAppend(&g, "set multiplot title ",
                  latex ? GnuplotQuoted(absl::StrReplaceAll(LatexEscaped(l.title), {{"\n", "\\\\"}}))
                        : GnuplotDoubleQuoted(l.title),
                  latex ? "\n" : " noenhanced\n");
  absl::StrAppend(&g, "set xrange [", t0, ":", t1, "]\n");
  absl::StrAppend(&g, absl::StrFormat("set lmargin at screen %.6f\nset rmargin at screen %.6f\n",
                                      l.left / l.width, 1 - l.right / l.width));
  const auto line_style = [&](std::size_t series) {
    return absl::StrFormat("lw %g %s", kRunWidth, GnuplotStyle(styles[series]));
  };
  const std::string reference_style =
      absl::StrFormat("lw %g lc rgb '%s' dt %s", kReferenceWidth, kReferenceColor, kReferenceDash);
  // A panel's curves (q_d on top), from its blocks `p` of the data file.
  const auto curves_of = [&](const Panel& panel, std::size_t p) {
    std::vector<std::string> elements, references;
    for (std::size_t c = 0; c < panel.curves.size(); ++c) {
      const Curve& curve = panel.curves[c];
      const auto [main, tail] = figure_data.blocks[p][c];
      std::string style;
      switch (curve.kind) {
        case Curve::kBand:
          style = absl::StrCat("using 1:2:3 with filledcurves fs transparent solid 0.22 noborder lc rgb '",
                               styles[curve.series].color, "'");
          break;
        case Curve::kReference:
          style = absl::StrCat("using 1:2 with lines ", reference_style);
          break;
        case Curve::kLine:
          style = absl::StrCat("using 1:2 with lines ", line_style(curve.series));
          break;
      }
      auto& into = curve.kind == Curve::kReference ? references : elements;
      for (const auto& [b, part] : {std::pair{main, &data[curve.series].main},
                                    std::pair{tail, &data[curve.series].tail}}) {
        if (b < 0) continue;
        // A part of few samples gets a point at each (a line of one sample is nothing); a
        // diverged run's full-rate tail of hundreds does not (a marker each made an SVG of
        // 2,890 markers, 376 KB).
        const bool few = curve.kind == Curve::kLine && part->rows < kFewRows;
        into.push_back(absl::StrCat(GnuplotQuoted(data_file), " index ", b, " ",
                                    few ? absl::StrReplaceAll(style, {{"with lines ", "with linespoints pt 7 ps 0.5 "}})
                                        : style,
                                    " notitle"));
      }
    }
    elements.insert(elements.end(), references.begin(), references.end());
    return elements;
  };
  for (std::size_t p = 0; p < figure.panels.size(); ++p) {
    const Panel& panel = figure.panels[p];
    const bool first = p == 0, last = p + 1 == figure.panels.size();
    absl::StrAppend(&g, absl::StrFormat("set tmargin at screen %.6f\nset bmargin at screen %.6f\n",
                                        1 - l.panels[p].first / l.height,
                                        1 - l.panels[p].second / l.height));
    absl::StrAppend(&g, "set ylabel ", GnuplotQuoted(panel.ylabel.In(latex)), "\n");
    absl::StrAppend(&g, "set xlabel ", GnuplotQuoted(last ? (latex ? "$t$ [s]" : "t [s]") : ""), "\n");
    absl::StrAppend(&g, last ? "set format x '% g'\n" : "set format x ''\n");
    absl::StrAppend(&g, YScale(panel.log_y, figure_data.ranges[p], latex));
    if (set.fault_time && first) {
      absl::StrAppend(&g, "set label 1 ", GnuplotQuoted("fault"), " at ", *set.fault_time,
                      ", graph 1 center offset 0,0.6 tc rgb '#555555' front\n");
    } else {
      absl::StrAppend(&g, "unset label 1\n");
    }
    if (first) {
      // Vertical with a row limit: gnuplot then fills the rows across (horizontal would choose
      // its own, fewer columns).
      absl::StrAppend(&g, absl::StrFormat("set key at screen %.6f, screen %.6f center top vertical "
                                          "maxrows %d Left reverse nobox noopaque samplen 2.5 "
                                          "spacing 1.1 width 1\n",
                                          (l.left + 0.5 * l.PlotWidth()) / l.width,
                                          1 - l.legend_top / l.height, l.legend_rows));
    } else {
      absl::StrAppend(&g, "set key off\n");
    }
    absl::StrAppend(&g, RangeCommand(figure_data.ranges[p], panel.log_y));
    std::vector<std::string> elements = curves_of(panel, p);
    if (first) {
      // The legend's entries, one per run and the reference, drawn as nothing.
      for (std::size_t k : LegendSeries(figure)) {
        elements.push_back(absl::StrCat("NaN with lines ", line_style(k), " title ",
                                        Quoted(set.series[k].label, latex), latex ? "" : " noenhanced"));
      }
      if (HasReference(figure)) {
        elements.push_back(absl::StrCat("NaN with lines ", reference_style, " title ",
                                        GnuplotQuoted(latex ? "$q_d$" : "q_d")));
      }
    }
    elements.push_back("NaN notitle");  // a panel whose runs have no finite value still draws
    absl::StrAppend(&g, "plot ", absl::StrJoin(elements, ", \\\n     "), "\n");
  }
  if (figure.inset) {
    // Over its host panel: a white box hides the curves under it and its tic labels, then the
    // inset's own time axis, tics 1, 2 or 5 times a power of ten apart, and no legend (the
    // figure's names every run).
    const Inset& inset = *figure.inset;
    const Layout::Box& box = l.inset;
    const Layout::Box& under = l.inset_background;
    const std::size_t p = figure.panels.size();
    absl::StrAppend(&g, absl::StrFormat(
        "set object 1 rectangle from screen %.6f, screen %.6f to screen %.6f, screen %.6f "
        "fillcolor rgb '#ffffff' fillstyle solid 1.0 border lc rgb '#bbbbbb' lw 0.5 behind\n",
        under.left / l.width, 1 - under.bottom / l.height, under.right / l.width,
        1 - under.top / l.height));
    absl::StrAppend(&g, absl::StrFormat("set lmargin at screen %.6f\nset rmargin at screen %.6f\n"
                                        "set tmargin at screen %.6f\nset bmargin at screen %.6f\n",
                                        box.left / l.width, box.right / l.width,
                                        1 - box.top / l.height, 1 - box.bottom / l.height));
    absl::StrAppend(&g, "set xrange [", inset.t0, ":", inset.t1, "]\nset xtics ",
                    TicStep(inset.t0, inset.t1, 3), "\nset format x '% g'\nset xlabel ''\n"
                    "set ylabel ''\nset key off\nunset label 1\nunset arrow 1\n");
    absl::StrAppend(&g, YScale(inset.panel.log_y, figure_data.ranges[p], latex));
    absl::StrAppend(&g, RangeCommand(figure_data.ranges[p], inset.panel.log_y));
    std::vector<std::string> elements = curves_of(inset.panel, p);
    elements.push_back("NaN notitle");
    absl::StrAppend(&g, "plot ", absl::StrJoin(elements, ", \\\n     "), "\n");
    absl::StrAppend(&g, "unset object 1\nset xtics autofreq\n", FaultMark(set));
  }
  absl::StrAppend(&g, "unset multiplot\nunset output\n");
  return g;
}

// A figure ready to draw: its script and its data, by their names in the output directory.
struct FigureFiles {
  std::string stem;
  std::string script_name;  // "plot/STEM.gp"
  std::string script;
  std::vector<std::pair<std::string, std::string>> data;  // "plot/STEM_150dpi.dat", its text
};

std::string Preamble(const FigureSet& set, const std::string& stem) {
  std::string g = absl::StrCat(
      "# armbench figure ", stem, "; redraw from the output directory: gnuplot plot/", stem,
      ".gp\nreset\nset encoding utf8\nset grid lc rgb '#dddddd' lw 0.5\n"
      "set tics nomirror out scale 0.5\nset border 3\nset clip two\nset samples 2\n"
      "set ytics offset 0.3,0\nset ylabel offset 1.2,0\nset xlabel offset 0,0.6\n");
  return g + FaultMark(set);
}

std::vector<FigureFiles> BuildFigures(const FigureSet& set, const std::vector<SeriesData>& data) {
  std::vector<FigureFiles> out;
  const double end = TimeEnd(set, data);
  for (const FigureSpec& figure : Figures(set)) {
    double t0 = 0, t1 = end;
    if (figure.time_range) {
      std::tie(t0, t1) = *figure.time_range;
    } else if (set.window) {
      std::tie(t0, t1) = *set.window;
    }
    const std::vector<std::size_t> legend = LegendSeries(figure);
    std::size_t longest = 3;
    for (std::size_t k : legend) longest = std::max(longest, set.series[k].label.size());
    const Layout layout = LayoutOf(set, figure, legend.size() + (HasReference(figure) ? 1 : 0), longest);
    FigureFiles files;
    files.stem = figure.stem;
    files.script_name = absl::StrCat("plot/", figure.stem, ".gp");
    files.script = Preamble(set, figure.stem);
    std::map<double, FigureData> by_dpi;  // one data file per resolution the formats need
    for (const std::string& format : set.formats) {
      const double dpi = DpiOf(format);
      auto it = by_dpi.find(dpi);
      if (it == by_dpi.end()) {
        it = by_dpi.emplace(dpi, WriteData(set, data, figure, layout, dpi, t0, t1)).first;
        files.data.emplace_back(DataName(figure.stem, dpi), it->second.text);
      }
      files.script += FigureCommands(set, data, figure, it->second, DataName(figure.stem, dpi),
                                     layout, format, t0, t1);
    }
    out.push_back(std::move(files));
  }
  return out;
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

}  // namespace

absl::StatusOr<FigureSize> ParseFigureSize(const std::string& text, const std::string& flag) {
  const std::string value = absl::AsciiStrToLower(absl::StripAsciiWhitespace(text));
  if (value == "column") return FigureSize{3.5, 0};
  if (value == "page") return FigureSize{7.16, 0};
  const std::vector<std::string> parts = absl::StrSplit(value, 'x');
  double w = 0, h = 0;
  if (parts.size() != 2 || !absl::SimpleAtod(parts[0], &w) || !absl::SimpleAtod(parts[1], &h)) {
    return absl::InvalidArgumentError(absl::StrCat(
        flag, ": must be column, page or WxH in inches (e.g. 5x3), got '", text, "'"));
  }
  // A figure smaller than a stamp has no room for its axes; larger than A0 is a mistake.
  for (const auto& [name, v] : {std::pair<const char*, double>{"W", w}, {"H", h}}) {
    if (!(v >= 1.5 && v <= 40)) {
      return absl::InvalidArgumentError(absl::StrCat(flag, ": ", name,
                                                     " must be in [1.5, 40] inches, got ", parts[name[0] == 'W' ? 0 : 1]));
    }
  }
  return FigureSize{w, h};
}

absl::StatusOr<std::pair<double, double>> ParseTimeWindow(const std::string& text,
                                                          const std::string& flag) {
  const std::vector<std::string> parts = absl::StrSplit(text, ',');
  double t0 = 0, t1 = 0;
  if (parts.size() != 2 || !absl::SimpleAtod(absl::StripAsciiWhitespace(parts[0]), &t0) ||
      !absl::SimpleAtod(absl::StripAsciiWhitespace(parts[1]), &t1) || !std::isfinite(t0) ||
      !std::isfinite(t1)) {
    return absl::InvalidArgumentError(
        absl::StrCat(flag, ": must be T0,T1 in seconds (e.g. 0,0.5), got '", text, "'"));
  }
  if (!(t0 >= 0)) {
    return absl::InvalidArgumentError(absl::StrCat(flag, ": T0 must be >= 0, got ", parts[0]));
  }
  if (!(t1 > t0)) {
    return absl::InvalidArgumentError(
        absl::StrCat(flag, ": T1 must be > T0 = ", parts[0], ", got ", parts[1]));
  }
  return std::make_pair(t0, t1);
}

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

std::string FigureFileName(const std::string& stem, const std::string& format) {
  return format == "tex" ? absl::StrCat("tex/", stem, ".tex") : absl::StrCat(stem, ".", format);
}

std::string GnuplotDoubleQuoted(const std::string& text) {
  return absl::StrCat(
      "\"", absl::StrReplaceAll(text, {{"\\", "\\\\"}, {"\"", "\\\""}, {"\n", "\\n"}}), "\"");
}

std::string WrapAtCommas(const std::string& text, std::size_t width) {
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

std::vector<std::pair<std::string, std::string>> FigureScripts(const FigureSet& set) {
  std::vector<std::pair<std::string, std::string>> out;
  for (FigureFiles& f : BuildFigures(set, LoadData(set))) {
    out.emplace_back(std::move(f.script_name), std::move(f.script));
  }
  return out;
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
  const auto start = std::chrono::steady_clock::now();
  const std::string gnuplot = FindGnuplot();
  if (gnuplot.empty()) return absl::NotFoundError("gnuplot not found");
  std::error_code ec;
  const fs::path dir = fs::absolute(set.out_dir, ec);
  fs::create_directories(dir / "plot", ec);
  if (std::find(set.formats.begin(), set.formats.end(), "tex") != set.formats.end()) {
    fs::create_directories(dir / "tex", ec);
  }
  const std::vector<FigureFiles> figures = BuildFigures(set, LoadData(set));
  const auto write = [](const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::trunc);
    out << text;
    return static_cast<bool>(out);
  };
  std::string all = "# armbench figures; redraw them all from this directory: gnuplot plot.gp\n";
  for (const FigureFiles& f : figures) {
    for (const auto& [name, text] : f.data) {
      if (!write(dir / name, text)) {
        return absl::PermissionDeniedError(absl::StrCat((dir / name).string(), ": cannot write"));
      }
    }
    if (!write(dir / f.script_name, f.script)) {
      return absl::PermissionDeniedError(absl::StrCat((dir / f.script_name).string(), ": cannot write"));
    }
    absl::StrAppend(&all, "load ", GnuplotQuoted(f.script_name), "\n");
  }
  if (!write(dir / "plot.gp", all)) {
    return absl::PermissionDeniedError(absl::StrCat((dir / "plot.gp").string(), ": cannot write"));
  }
  // One gnuplot per figure, as many at once as there are cores; each its own log.
  std::vector<int> status(figures.size(), 0);
  std::atomic<std::size_t> next{0};
  const std::size_t lanes = std::min<std::size_t>(
      figures.size(), std::max(1u, std::thread::hardware_concurrency()));
  {
    std::vector<std::jthread> workers;
    for (std::size_t w = 0; w < lanes; ++w) {
      workers.emplace_back([&] {
        for (std::size_t i = next++; i < figures.size(); i = next++) {
          status[i] = SpawnGnuplot(gnuplot, dir.string(), figures[i].script_name,
                                   (dir / "plot" / (figures[i].stem + ".log")).string(), /*chdir=*/true);
        }
      });
    }
  }
  FiguresWritten written;
  std::string log;
  for (std::size_t i = 0; i < figures.size(); ++i) {
    const fs::path log_path = dir / "plot" / (figures[i].stem + ".log");
    const std::string this_log = ReadAll(log_path.string());
    fs::remove(log_path, ec);
    log += this_log;
    std::vector<std::string> files;
    for (const std::string& format : set.formats) {
      files.push_back(FigureFileName(figures[i].stem, format));
      if (format == "tex") files.push_back(absl::StrCat("tex/", figures[i].stem, ".pdf"));
    }
    if (status[i] != 0) {
      const GnuplotError error = ParseError(this_log, figures[i].script_name);
      std::vector<std::string> named;
      for (const std::string& f : files) {
        fs::remove(dir / f, ec);  // no blank or partial figure
        if (!absl::StrContains(f, "tex/") || absl::EndsWith(f, ".tex")) named.push_back(f);
      }
      written.failures.push_back(absl::StrCat(figures[i].stem, " (", absl::StrJoin(named, ", "),
                                              "): gnuplot: ", error.message));
      continue;
    }
    for (const std::string& f : files) {
      const fs::path path = fs::path(set.out_dir) / f;
      if (fs::exists(path, ec)) written.files.push_back(path.string());
    }
  }
  for (const FigureFiles& f : figures) {
    written.scripts.push_back((fs::path(set.out_dir) / f.script_name).string());
    for (const auto& data_file : f.data) {
      written.scripts.push_back((fs::path(set.out_dir) / data_file.first).string());
    }
  }
  if (log.empty()) {
    fs::remove(dir / "gnuplot.log", ec);
  } else {
    write(dir / "gnuplot.log", log);
  }
  written.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return written;
}

}  // namespace armbench::client
