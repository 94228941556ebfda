#include "client/figures/study_figures.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/str_split.h"
#include "client/figures/figure_title.h"
#include "sim/palette.h"
#include "client/figures/plots.h"
#include "client/manifest.h"
#include "client/runner.h"
#include "client/study_axes.h"
#include "client/study_output.h"
#include "client/study_spec.h"

namespace armbench::client {
namespace {

using sim::GnuplotStyle;
using sim::LawStyle;
using sim::SequentialColor;
using sim::SequentialPalette;
using sim::StyleOf;

namespace fs = std::filesystem;

// The figures' outputs are named with this extension once, repeated per format at the end.
constexpr absl::string_view kExtension = "@FORMAT@";

// The point shapes of a study's variants when the colours say the other axes' values: filled
// circle, square, triangle, diamond, inverted triangle, pentagon.
constexpr int kVariantPoints[] = {7, 5, 9, 13, 11, 15};

// A name usable in a file name.
std::string Stem(const std::string& name) {
  std::string out;
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) || c == '_' ? c : '_';
  return out;
}

// The metric with its unit as the runs' headers define it (RunHeader.metrics).
std::string AxisLabel(const std::vector<v1::SweepResponse>& results, const std::string& metric) {
  for (const v1::SweepResponse& r : results) {
    for (const v1::MetricInfo& info : r.header().metrics()) {
      if (info.name() != metric) continue;
      return info.unit().empty() ? metric : absl::StrCat(metric, " [", info.unit(), "]");
    }
  }
  return metric;
}

// A grid axis' label: its name, and "(log scale)" for a logspace one.
std::string AxisTitle(const v1::StudyAxis& axis) {
  return axis.has_logspace() ? AxisName(axis) + " (log scale)" : AxisName(axis);
}

bool Completed(const v1::SweepResponse& r) {
  return r.summary().reason() == v1::END_REASON_COMPLETED;
}

// The study's numeric grid axes that take more than one value in `results`: its dimensions. An
// axis with one value is a constant of the study (a figure against it would stack every run at
// one x; the titles name its value), and one with a value that is not a number has no axis to
// draw on.
std::vector<const v1::StudyAxis*> Dimensions(const v1::StudySpec& spec,
                                             const std::vector<v1::SweepResponse>& results) {
  std::vector<const v1::StudyAxis*> out;
  for (const v1::StudyAxis& axis : spec.axes()) {
    std::set<double> values;
    bool numeric = !results.empty();
    for (const v1::SweepResponse& r : results) {
      const auto x = CoordinateValue(r, AxisName(axis));
      numeric = numeric && x.has_value();
      if (x) values.insert(*x);
    }
    if (numeric && values.size() > 1) out.push_back(&axis);
  }
  return out;
}

// What every point of the study shares beyond its axes: the base's preset and overrides (its
// fields, its and the study's --set entries) and the grid axes that take one value.
std::string BaseCaption(const v1::StudySpec& spec, const std::vector<v1::SweepResponse>& results) {
  const v1::SimulateRequest& base = spec.base();
  std::vector<std::string> parts = {base.preset().empty() ? "library defaults (no preset)"
                                                          : base.preset()};
  const std::vector<std::string> fields =
      FieldsSet(base, {"preset", "controller", "summary_only", "set", "context"});
  parts.insert(parts.end(), fields.begin(), fields.end());
  parts.insert(parts.end(), base.set().begin(), base.set().end());
  parts.insert(parts.end(), spec.set().begin(), spec.set().end());
  const std::vector<std::string> varying = VaryingAxes(spec, results);
  for (const v1::StudyAxis& axis : spec.axes()) {
    const std::string name = AxisName(axis);
    if (results.empty() || std::find(varying.begin(), varying.end(), name) != varying.end()) {
      continue;
    }
    parts.push_back(absl::StrCat(name, "=", CoordinateText(results.front(), name)));
  }
  return absl::StrJoin(parts, ", ");
}

// A variant's law (its controller's registry name) and its style in the compare look.
struct VariantStyle {
  std::string law;
  int of_law{0};  // 0: the law's first variant, 1: its second, ...
  LawStyle style;
};

// Each variant's style in the compare look: its law's colour and dash, a further variant of the
// same law the next variant dash (sim/palette.h).
std::map<std::string, VariantStyle> VariantStyles(const v1::StudySpec& spec,
                                                  const std::vector<std::string>& labels) {
  std::map<std::string, VariantStyle> out;
  std::map<std::string, int> of_law;
  for (const std::string& label : labels) {
    v1::Controller controller = spec.base().controller();
    for (const v1::StudyVariant& v : spec.variants()) {
      if (v.label() == label && v.controller().params_case() != v1::Controller::PARAMS_NOT_SET) {
        controller = v.controller();
      }
    }
    const std::string law = ControllerName(controller);
    const int n = of_law[law]++;
    VariantStyle& v = out.emplace(label, VariantStyle{law, n, StyleOf(law, n)}).first->second;
    v.style.law = v.law;  // its own copy of the name, not the loop's
  }
  return out;
}

// What every figure is drawn from, and the script the figures are appended to.
struct StudyPlot {
  const v1::StudySpec& spec;
  const std::vector<v1::SweepResponse>& results;
  std::vector<std::string> metrics;
  std::vector<std::string> labels;
  fs::path dir;     // the study's output directory
  fs::path plots;   // DIR/plots: the data files
  std::string caption;  // BaseCaption, wrapped
  std::map<std::string, VariantStyle> styles;
  std::string commands;     // every figure's, outputs named with kExtension
  std::vector<std::string> files;  // every figure, by its path under DIR without the extension

  // Starts the figure `stem` of metric `m`, in DIR/<m>/, with its title over the caption.
  absl::Status Figure(const std::string& m, const std::string& stem, const std::string& title) {
    const std::string file = absl::StrCat(Stem(m), "/", stem);
    if (absl::Status s = CreateDirectories((dir / Stem(m)).string()); !s.ok()) return s;
    files.push_back(file);
    absl::StrAppend(&commands, "\nset output ", GnuplotQuoted(absl::StrCat(file, ".", kExtension)),
                    "\nset title ", GnuplotDoubleQuoted(absl::StrCat(title, "\n", caption)), "\n");
    return absl::OkStatus();
  }
  absl::Status WriteData(const std::string& stem, const std::string& data) const {
    return WriteTextFile((plots / (stem + ".dat")).string(), data);
  }
};

// The values of the study's other dimensions at a run ("c=10, t=2"), in the order of their
// values (axis by axis) among the results.
struct OtherPoints {
  std::vector<std::string> names;  // the other dimensions
  std::vector<std::string> points;  // sorted by the axes' values
  std::string Of(const v1::SweepResponse& r) const {
    std::vector<std::string> parts;
    for (const std::string& n : names) parts.push_back(absl::StrCat(n, "=", CoordinateText(r, n)));
    return absl::StrJoin(parts, ", ");
  }
};

OtherPoints OtherPointsOf(const StudyPlot& plot, const std::vector<const v1::StudyAxis*>& others) {
  OtherPoints out;
  for (const v1::StudyAxis* axis : others) out.names.push_back(AxisName(*axis));
  std::map<std::vector<double>, std::string> sorted;
  for (const v1::SweepResponse& r : plot.results) {
    std::vector<double> key;
    for (const std::string& n : out.names) key.push_back(CoordinateValue(r, n).value_or(NAN));
    sorted.emplace(key, out.Of(r));
  }
  for (const auto& [key, text] : sorted) out.points.push_back(text);
  return out;
}

// Metric `m` against `axis`. A curve per variant and, when the study has other dimensions, per
// value of theirs: without others each variant is drawn in its law's colour and dash (the
// compare look); with others their values are the colours (the sequential ramp, in their order)
// and each variant has its own point shape and dash, so a point's colour says where it lies on
// the axes the x axis does not show, and the legend names both. Failed runs as × at the lowest
// value, in their curve's colour. Lines join a curve's points (one value each of x) unless the
// study samples (Monte Carlo: many points at each x) or zips its axes (the others move with x).
absl::Status AddMetricAgainstAxis(StudyPlot& plot, const v1::StudyAxis& axis,
                                  const std::vector<const v1::StudyAxis*>& others,
                                  const std::string& m, bool lines) {
  const std::string name = AxisName(axis);
  const std::string stem = absl::StrCat(Stem(m), "_vs_", Stem(name));
  double lowest = INFINITY;
  for (const v1::SweepResponse& r : plot.results) {
    if (const auto v = RunMetric(r, m); v && Completed(r)) lowest = std::min(lowest, *v);
  }
  if (!std::isfinite(lowest)) return absl::OkStatus();
  const OtherPoints other = OtherPointsOf(plot, others);
  const std::vector<std::string> points = other.names.empty() ? std::vector<std::string>{""}
                                                              : other.points;
  std::string data;
  std::vector<std::string> curves;
  int block = 0;
  for (std::size_t v = 0; v < plot.labels.size(); ++v) {
    const std::string& label = plot.labels[v];
    for (std::size_t p = 0; p < points.size(); ++p) {
      std::vector<std::pair<double, std::string>> ok, failed;
      for (const v1::SweepResponse& r : plot.results) {
        if (r.variant() != label || other.Of(r) != points[p]) continue;
        const double x = *CoordinateValue(r, name);
        const auto value = RunMetric(r, m);
        if (Completed(r) && value) {
          ok.emplace_back(x, absl::StrCat(FormatNumber(x), " ", FormatNumber(*value), "\n"));
        } else {
          failed.emplace_back(x, absl::StrCat(FormatNumber(x), " ", FormatNumber(lowest), "\n"));
        }
      }
      if (ok.empty() && failed.empty()) continue;
      std::stable_sort(ok.begin(), ok.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      const LawStyle& law = plot.styles.at(label).style;
      std::string color(law.color), dash(law.dash);
      int point = 7;
      if (!other.names.empty()) {
        color = SequentialColor(p, points.size());
        dash = v == 0 ? "solid" : std::string(StyleOf("", static_cast<int>(v)).dash);
        point = kVariantPoints[v % std::size(kVariantPoints)];
      }
      std::vector<std::string> entry;
      if (other.names.empty() || plot.labels.size() > 1) entry.push_back(label);
      if (!points[p].empty()) entry.push_back(points[p]);
      const std::string title = absl::StrJoin(entry, ", ");
      const std::string style = absl::StrFormat("lc rgb '%s' dt %s", color, dash);
      std::string text;
      for (const auto& row : ok) text += row.second;
      absl::StrAppend(&data, text.empty() ? "nan nan\n" : text, "\n\n");
      curves.push_back(absl::StrFormat("'plots/%s.dat' index %d with %s pt %d ps 1 lw 1.5 %s title %s",
                                       stem, block++, lines ? "linespoints" : "points", point,
                                       style, GnuplotQuoted(title)));
      if (!failed.empty()) {
        for (const auto& row : failed) data += row.second;
        data += "\n\n";
        curves.push_back(absl::StrFormat(
            "'plots/%s.dat' index %d with points pt 2 ps 1.6 lw 2 lc rgb '%s' title %s", stem,
            block++, color, GnuplotQuoted(title + " failed")));
      }
    }
  }
  if (absl::Status s = plot.WriteData(stem, data); !s.ok()) return s;
  if (absl::Status s = plot.Figure(m, stem, absl::StrCat(plot.spec.name(), ": ", m, " against ", name));
      !s.ok()) {
    return s;
  }
  absl::StrAppend(&plot.commands, axis.has_logspace() ? "set logscale x\n" : "unset logscale x\n",
                  "set xlabel ", GnuplotQuoted(AxisTitle(axis)),
                  "\nset ylabel ", GnuplotQuoted(AxisLabel(plot.results, m)), "\nplot ",
                  absl::StrJoin(curves, ", \\\n     "), "\n");
  return absl::OkStatus();
}

// A map of metric `m` for variant `label` over a 2-D product grid without sampling: each run a
// square at its (x, y) coloured by its value, each failed run a ×, so that every value is seen
// (pm3d's cells would colour (n−1)·(m−1) cells by one corner each and hide the rest).
absl::Status AddHeatmap(StudyPlot& plot, const v1::StudyAxis& x_axis, const v1::StudyAxis& y_axis,
                        const std::string& label, const std::string& m) {
  const std::string xn = AxisName(x_axis), yn = AxisName(y_axis);
  std::string ok, failed;
  for (const v1::SweepResponse& r : plot.results) {
    if (r.variant() != label) continue;
    const double x = *CoordinateValue(r, xn), y = *CoordinateValue(r, yn);
    if (const auto v = RunMetric(r, m); v && Completed(r)) {
      absl::StrAppend(&ok, FormatNumber(x), " ", FormatNumber(y), " ", FormatNumber(*v), "\n");
    } else {
      absl::StrAppend(&failed, FormatNumber(x), " ", FormatNumber(y), "\n");
    }
  }
  if (ok.empty()) return absl::OkStatus();
  const std::string stem = absl::StrCat("heatmap_", Stem(m), "_", Stem(label));
  if (absl::Status s =
          plot.WriteData(stem, absl::StrCat(ok, "\n\n", failed.empty() ? "nan nan\n" : failed));
      !s.ok()) {
    return s;
  }
  if (absl::Status s = plot.Figure(
          m, stem, absl::StrCat(plot.spec.name(), ", ", label, ": ", m, " (×: the run failed)"));
      !s.ok()) {
    return s;
  }
  absl::StrAppend(
      &plot.commands, x_axis.has_logspace() ? "set logscale x\n" : "unset logscale x\n",
      y_axis.has_logspace() ? "set logscale y\n" : "unset logscale y\n", "set xlabel ",
      GnuplotQuoted(AxisTitle(x_axis)), "\nset ylabel ", GnuplotQuoted(AxisTitle(y_axis)),
      "\nset cblabel ",
      GnuplotQuoted(AxisLabel(plot.results, m)), "\n", SequentialPalette(),
      "\nset offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05\n"
      "plot 'plots/",
      stem,
      ".dat' index 0 using 1:2:3 with points pt 5 ps 3 lc palette "
      "notitle, \\\n     'plots/",
      stem,
      ".dat' index 1 using 1:2 with points pt 2 ps 2 lw 2 lc rgb 'black' notitle\n"
      "set offsets 0, 0, 0, 0\nunset logscale x\nunset logscale y\n");
  return absl::OkStatus();
}

// The ECDF of metric `m` for a Monte Carlo study: one curve per variant and grid point (the
// values of the grid axes that vary, "polarity=negative"), so that a distribution is never a
// mixture of conditions the study tells apart. Each variant in its law's colour, each grid
// point its dash.
absl::Status AddEcdf(StudyPlot& plot, const std::vector<std::string>& varying,
                     const std::vector<std::string>& grid_points, const std::string& m) {
  const std::string stem = absl::StrCat("ecdf_", Stem(m));
  std::string data;
  std::vector<std::string> curves;
  int block = 0;  // the data file's blocks
  for (const std::string& label : plot.labels) {
    const VariantStyle& variant = plot.styles.at(label);
    for (std::size_t g = 0; g < grid_points.size(); ++g) {
      const std::string& point = grid_points[g];
      const std::string curve = point.empty() ? label : absl::StrCat(label, ", ", point);
      const LawStyle style = StyleOf(
          variant.law, variant.of_law * static_cast<int>(grid_points.size()) + static_cast<int>(g));
      const std::string line = absl::StrFormat("lw 1.5 %s", GnuplotStyle(style));
      std::vector<double> values;
      int failed = 0, finished = 0;
      for (const v1::SweepResponse& r : plot.results) {
        if (r.variant() != label || GridPoint(r, varying) != point) continue;
        ++finished;
        const auto v = RunMetric(r, m);
        if (Completed(r) && v) {
          values.push_back(*v);
        } else {
          ++failed;
        }
      }
      if (finished == 0) continue;
      if (values.empty()) {  // every run failed: no curve, but the legend says so
        curves.push_back(
            absl::StrFormat("NaN with steps %s title %s", line,
                            GnuplotQuoted(absl::StrFormat("%s (all %d failed)", curve, finished))));
        continue;
      }
      std::sort(values.begin(), values.end());
      // The share of all finished runs at or below each value: failures keep it below 1.
      for (std::size_t i = 0; i < values.size(); ++i) {
        absl::StrAppend(&data, FormatNumber(values[i]), " ",
                        FormatNumber(static_cast<double>(i + 1) / finished), "\n");
      }
      data += "\n\n";
      curves.push_back(absl::StrFormat(
          "'plots/%s.dat' index %d with steps %s title %s", stem, block, line,
          GnuplotQuoted(failed ? absl::StrFormat("%s (%d of %d failed)", curve, failed, finished)
                               : curve)));
      ++block;
    }
  }
  if (curves.empty()) return absl::OkStatus();
  if (absl::Status s = plot.WriteData(stem, data); !s.ok()) return s;
  if (absl::Status s = plot.Figure(m, stem, absl::StrCat(plot.spec.name(), ": ECDF of ", m));
      !s.ok()) {
    return s;
  }
  absl::StrAppend(&plot.commands, "set xlabel ",
                  GnuplotQuoted(AxisLabel(plot.results, m)),
                  "\nset ylabel 'fraction of runs'\nset yrange [0:1.05]\nplot ",
                  absl::StrJoin(curves, ", \\\n     "),
                  "\nset yrange [*:*]\n");
  return absl::OkStatus();
}

// The study's first grid axis that varies and takes a value that is not a number (a preset, a
// named case): the columns of its matrix figure; null when there is none.
const v1::StudyAxis* CategoricalAxis(const v1::StudySpec& spec,
                                     const std::vector<v1::SweepResponse>& results) {
  const std::vector<std::string> varying = VaryingAxes(spec, results);
  for (const v1::StudyAxis& axis : spec.axes()) {
    const std::string name = AxisName(axis);
    if (std::find(varying.begin(), varying.end(), name) == varying.end()) continue;
    for (const v1::SweepResponse& r : results) {
      if (!CoordinateValue(r, name).has_value()) return &axis;
    }
  }
  return nullptr;
}

// The values of `axis` among the results: in the spec's order, then any other the results show.
std::vector<std::string> ColumnValues(const v1::StudyAxis& axis,
                                      const std::vector<v1::SweepResponse>& results) {
  std::vector<std::string> out;
  const std::string name = AxisName(axis);
  std::vector<std::string> seen;
  for (const v1::SweepResponse& r : results) seen.push_back(CoordinateText(r, name));
  if (auto values = AxisValues(axis); values.ok()) {
    for (const std::string& v : *values) {
      if (std::find(seen.begin(), seen.end(), v) != seen.end()) out.push_back(v);
    }
  }
  for (const std::string& v : seen) {
    if (std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
  }
  return out;
}

// One cell of a matrix: the run of `label` at column value `column` and panel `panel`.
const v1::SweepResponse* Cell(const StudyPlot& plot, const std::string& columns_name,
                              const std::vector<std::string>& others, const std::string& label,
                              const std::string& column, const std::string& panel) {
  for (const v1::SweepResponse& r : plot.results) {
    if (r.variant() == label && CoordinateText(r, columns_name) == column &&
        GridPoint(r, others) == panel) {
      return &r;
    }
  }
  return nullptr;
}

// A cell's text: the metric's value (4 significant digits), or how the run ended.
std::string CellText(const v1::SweepResponse& r, const std::string& m) {
  if (!Completed(r)) return EndReasonName(r.summary().reason());
  const auto v = RunMetric(r, m);
  return v ? absl::StrFormat("%.4g", *v) : "undefined";
}

// The matrix of metric `m`: a row per variant (the laws), a column per value of `columns` (the
// fault classes: presets or named cases), one figure per value of the other varying axes (a
// severity: `matrix_<m>_<panel>`). A completed run's cell is coloured by its value (a log scale
// when the values span a decade or more) and says it; a failed run's cell is grey with a × and
// its end reason. Beside the figures, the same cells as a table (DIR/<m>/matrix_<m>.csv and .md:
// a row per variant, a column per value and panel).
absl::Status AddMatrix(StudyPlot& plot, const v1::StudyAxis& columns, const std::string& m) {
  const std::string columns_name = AxisName(columns);
  std::vector<std::string> others;
  for (const std::string& name : VaryingAxes(plot.spec, plot.results)) {
    if (name != columns_name) others.push_back(name);
  }
  const std::vector<std::string> values = ColumnValues(columns, plot.results);
  const std::vector<std::string> panels = GridPoints(plot.results, others);
  const int rows = static_cast<int>(plot.labels.size());
  std::string xtics, ytics;
  for (std::size_t c = 0; c < values.size(); ++c) {
    absl::StrAppend(&xtics, c ? ", " : "", GnuplotQuoted(values[c]), " ", c);
  }
  for (int v = 0; v < rows; ++v) {  // the first variant on top
    absl::StrAppend(&ytics, v ? ", " : "", GnuplotQuoted(plot.labels[v]), " ", rows - 1 - v);
  }
  std::vector<std::string> header = {"variant"};
  std::vector<std::vector<std::string>> table(plot.labels.size());
  for (std::size_t v = 0; v < plot.labels.size(); ++v) table[v].push_back(plot.labels[v]);
  for (const std::string& panel : panels) {
    std::string ok, failed, labels;
    std::vector<double> finite;
    for (int v = 0; v < rows; ++v) {
      for (std::size_t c = 0; c < values.size(); ++c) {
        const v1::SweepResponse* r =
            Cell(plot, columns_name, others, plot.labels[v], values[c], panel);
        if (v == 0) {
          header.push_back(panel.empty() ? values[c]
                                         : absl::StrCat(values[c], " (", panel, ")"));
        }
        table[v].push_back(r == nullptr ? "" : CellText(*r, m));
        if (r == nullptr) continue;
        const std::string at = absl::StrCat(c, " ", rows - 1 - v);
        const auto value = RunMetric(*r, m);
        if (Completed(*r) && value) {
          absl::StrAppend(&ok, at, " ", FormatNumber(*value), "\n");
          absl::StrAppend(&labels, at, " ", GnuplotDoubleQuoted(CellText(*r, m)), "\n");
          finite.push_back(*value);
        } else {
          absl::StrAppend(&failed, at, " ", GnuplotDoubleQuoted(CellText(*r, m)), "\n");
        }
      }
    }
    if (ok.empty() && failed.empty()) continue;
    const std::string stem = panel.empty()
                                 ? absl::StrCat("matrix_", Stem(m))
                                 : absl::StrCat("matrix_", Stem(m), "_", Stem(panel));
    if (absl::Status s = plot.WriteData(
            stem, absl::StrCat(ok.empty() ? "nan nan nan\n" : ok, "\n\n",
                               failed.empty() ? "nan nan \"\"\n" : failed, "\n\n",
                               labels.empty() ? "nan nan \"\"\n" : labels));
        !s.ok()) {
      return s;
    }
    std::string title = absl::StrCat(plot.spec.name(), ": ", m, ", ", columns_name, " x variant");
    if (!panel.empty()) absl::StrAppend(&title, " at ", panel);
    if (absl::Status s = plot.Figure(m, stem, title); !s.ok()) return s;
    const auto [low, high] = std::minmax_element(finite.begin(), finite.end());
    const bool log = !finite.empty() && *low > 0.0 && *high >= 10.0 * *low;
    absl::StrAppend(
        &plot.commands, "unset logscale x\nunset logscale y\nunset grid\n",
        log ? "set logscale cb\n" : "unset logscale cb\n", "set xrange [-0.5:",
        values.size() - 0.5, "]\nset yrange [-0.5:", rows - 0.5, "]\nset xtics (", xtics,
        ")\nset ytics (", ytics, ")\nset xlabel ", GnuplotQuoted(columns_name),
        "\nset ylabel 'variant'\nset cblabel ",
        GnuplotQuoted(absl::StrCat(AxisLabel(plot.results, m), log ? " (log scale)" : "")), "\n",
        SequentialPalette(), "\nset style textbox opaque fc rgb 'white' noborder",
        "\nplot 'plots/", stem,
        ".dat' index 0 using 1:2:(0.5):(0.5):3 with boxxyerror fs solid 1.0 noborder lc palette "
        "notitle, \\\n     'plots/", stem,
        ".dat' index 1 using 1:2:(0.5):(0.5) with boxxyerror fs solid 1.0 noborder lc rgb "
        "'#d9d9d9' notitle, \\\n     'plots/", stem,
        ".dat' index 1 using 1:2 with points pt 2 ps 4 lw 3 lc rgb 'black' ",
        failed.empty() ? "notitle" : "title 'the run failed (its end reason in the cell)'",
        ", \\\n     'plots/", stem,
        ".dat' index 1 using 1:2:3 with labels offset 0,-1.5 notitle, \\\n     'plots/", stem,
        // The values on white boxes: readable on the darkest and the lightest cells.
        ".dat' index 2 using 1:2:3 with labels boxed notitle\n"
        "unset logscale cb\nset xrange [*:*]\nset yrange [*:*]\nset xtics autofreq\n"
        "set ytics autofreq\nset grid\n");
  }
  // The table beside the figures.
  std::string csv, markdown;
  const auto csv_row = [&](const std::vector<std::string>& row) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      absl::StrAppend(&csv, i ? "," : "", CsvField(row[i]));
    }
    csv += "\n";
  };
  const auto markdown_row = [&](const std::vector<std::string>& row) {
    markdown += "|";
    for (const std::string& cell : row) {
      absl::StrAppend(&markdown, " ", absl::StrReplaceAll(cell, {{"|", "\\|"}}), " |");
    }
    markdown += "\n";
  };
  csv_row(header);
  markdown_row(header);
  markdown += "|";
  for (std::size_t i = 0; i < header.size(); ++i) markdown += i ? " ---: |" : " --- |";
  markdown += "\n";
  for (const std::vector<std::string>& row : table) {
    csv_row(row);
    markdown_row(row);
  }
  const fs::path table_stem = plot.dir / Stem(m) / absl::StrCat("matrix_", Stem(m));
  if (absl::Status s = CreateDirectories((plot.dir / Stem(m)).string()); !s.ok()) return s;
  if (absl::Status s = WriteTextFile(table_stem.string() + ".csv", csv); !s.ok()) return s;
  return WriteTextFile(table_stem.string() + ".md",
                       absl::StrCat("# ", plot.spec.name(), ": ", m, " (",
                                    AxisLabel(plot.results, m), ")\n\n", markdown));
}

// Every figure of the study, appended to `plot`.
absl::Status AddFigures(StudyPlot& plot) {
  const std::vector<const v1::StudyAxis*> dimensions = Dimensions(plot.spec, plot.results);
  const bool sampled = IsMonteCarlo(plot.spec);
  const bool zipped = plot.spec.combine() == v1::STUDY_COMBINE_ZIP;
  for (const v1::StudyAxis* axis : dimensions) {
    // Zipped axes move together: at each x the others have one value, and colour says nothing.
    std::vector<const v1::StudyAxis*> others;
    if (!zipped) {
      for (const v1::StudyAxis* other : dimensions) {
        if (other != axis) others.push_back(other);
      }
    }
    for (const std::string& m : plot.metrics) {
      if (absl::Status s = AddMetricAgainstAxis(plot, *axis, others, m, !sampled); !s.ok()) {
        return s;
      }
    }
  }
  plot.commands += "unset logscale x\n";
  if (dimensions.size() == 2 && !zipped && !sampled) {
    for (const std::string& label : plot.labels) {
      for (const std::string& m : plot.metrics) {
        if (absl::Status s = AddHeatmap(plot, *dimensions[0], *dimensions[1], label, m);
            !s.ok()) {
          return s;
        }
      }
    }
  }
  if (const v1::StudyAxis* columns = CategoricalAxis(plot.spec, plot.results);
      columns != nullptr && !sampled) {
    for (const std::string& m : plot.metrics) {
      if (absl::Status s = AddMatrix(plot, *columns, m); !s.ok()) return s;
    }
  }
  if (sampled) {
    const std::vector<std::string> varying = VaryingAxes(plot.spec, plot.results);
    const std::vector<std::string> grid_points = GridPoints(plot.results, varying);
    for (const std::string& m : plot.metrics) {
      if (absl::Status s = AddEcdf(plot, varying, grid_points, m); !s.ok()) return s;
    }
  }
  return absl::OkStatus();
}

// DIR/plot.gp: the figures once per format, each format's pass from the same settings; then
// gnuplot on it. The figure files it draws.
absl::StatusOr<std::vector<std::string>> DrawScript(const StudyPlot& plot,
                                                    const std::vector<std::string>& formats) {
  std::vector<std::string> files;
  std::string script_text =
      "# armbench study figures, a folder per metric; rerun with: gnuplot plot.gp (in this "
      "directory)\n";
  for (const std::string& format : formats) {
    // Each format's pass starts from the same settings, whatever the last figure left.
    absl::StrAppend(&script_text, "\nreset\n",
                    "set encoding utf8\nset grid lc rgb '#dddddd'\nset tics nomirror\n"
                    // The legend below the plot: it takes no width from the data.
                    "set border 3\nset key below Left reverse samplen 2.5\n",
                    format == "svg"
                        ? "set terminal svg size 900,560 noenhanced font 'sans,11' "
                          "background '#ffffff'\n"
                        : "set terminal pngcairo size 900,560 noenhanced font 'sans,10'\n",
                    absl::StrReplaceAll(plot.commands, {{kExtension, format}}));
    for (const std::string& file : plot.files) {
      files.push_back((plot.dir / absl::StrCat(file, ".", format)).string());
    }
  }
  const std::string script = (plot.dir / "plot.gp").string();
  if (auto s = WriteTextFile(script, script_text); !s.ok()) return s;
  // gnuplot runs in the output directory, so the script's relative paths hold.
  if (auto s = RunGnuplot(
          plot.plots.string(), "run.gp",
          absl::StrCat("cd ", GnuplotQuoted(fs::absolute(plot.dir).string()), "\nload 'plot.gp'\n"));
      !s.ok()) {
    return s;
  }
  return files;
}

}  // namespace

absl::StatusOr<std::vector<std::string>> WriteStudyFigures(
    const std::string& dir, const v1::StudySpec& spec,
    const std::vector<v1::SweepResponse>& results, const std::vector<std::string>& wanted,
    const std::vector<std::string>& formats) {
  const std::string gnuplot = FindGnuplot();
  if (gnuplot.empty()) return absl::NotFoundError("gnuplot not found");
  const std::vector<std::string> labels = VariantLabels(spec);
  StudyPlot plot{spec,
                 results,
                 wanted.empty() ? StudyMetricNames(results) : wanted,
                 labels,
                 fs::path(dir),
                 fs::path(dir) / "plots",
                 WrapAtCommas(BaseCaption(spec, results), 110),
                 VariantStyles(spec, labels),
                 "",
                 {}};
  if (absl::Status s = CreateDirectories(plot.plots.string()); !s.ok()) return s;
  if (absl::Status s = AddFigures(plot); !s.ok()) return s;
  if (plot.files.empty()) return std::vector<std::string>{};
  return DrawScript(plot, formats);
}

}  // namespace armbench::client
