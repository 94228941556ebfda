#include "client/figures/study_figures.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "client/figures/plots.h"
#include "client/manifest.h"
#include "client/study_axes.h"
#include "client/study_output.h"
#include "client/study_spec.h"

namespace armbench::client {
namespace {

namespace fs = std::filesystem;

// The figures' outputs are named with this extension once, repeated per format at the end.
constexpr absl::string_view kExtension = "@FORMAT@";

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

bool Completed(const v1::SweepResponse& r) {
  return r.summary().reason() == v1::END_REASON_COMPLETED;
}

// The study's numeric grid axes that take more than one value in `results`: its dimensions. An
// axis with one value is a constant of the study (a figure against it would stack every run at
// one x), and one with a value that is not a number has no axis to draw on.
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

// What every figure is drawn from, and the script the figures are appended to.
struct StudyPlot {
  const v1::StudySpec& spec;
  const std::vector<v1::SweepResponse>& results;
  std::vector<std::string> metrics;
  std::vector<std::string> labels;
  fs::path plots;             // DIR/plots: the data files
  std::string commands;       // every figure's, outputs named with kExtension
  std::vector<std::string> stems;

  // Starts the figure `stem`.
  void Figure(const std::string& stem) {
    stems.push_back(stem);
    absl::StrAppend(&commands, "\nset output ", GnuplotQuoted(absl::StrCat(stem, ".", kExtension)),
                    "\n");
  }
  absl::Status WriteData(const std::string& stem, const std::string& data) const {
    return WriteTextFile((plots / (stem + ".dat")).string(), data);
  }
};

// Metric `m` against `axis`, per variant; failed runs as × at the lowest value. Lines join the
// points only when the axis is the study's one dimension (`one_line`).
absl::Status AddMetricAgainstAxis(StudyPlot& plot, const v1::StudyAxis& axis,
                                  const std::string& m, bool one_line) {
  const std::string name = AxisName(axis);
  const std::string stem = absl::StrCat(Stem(m), "_vs_", Stem(name));
  double lowest = INFINITY;
  for (const v1::SweepResponse& r : plot.results) {
    if (const auto v = RunMetric(r, m); v && Completed(r)) lowest = std::min(lowest, *v);
  }
  if (!std::isfinite(lowest)) return absl::OkStatus();
  std::string data;
  std::vector<std::string> curves;
  int block = 0, color = 0;
  for (const std::string& label : plot.labels) {
    ++color;
    std::string ok, failed;
    for (const v1::SweepResponse& r : plot.results) {
      if (r.variant() != label) continue;
      const double x = *CoordinateValue(r, name);
      const auto v = RunMetric(r, m);
      if (Completed(r) && v) {
        absl::StrAppend(&ok, FormatNumber(x), " ", FormatNumber(*v), "\n");
      } else {
        absl::StrAppend(&failed, FormatNumber(x), " ", FormatNumber(lowest), "\n");
      }
    }
    absl::StrAppend(&data, ok.empty() ? "nan nan\n" : ok, "\n\n");
    curves.push_back(absl::StrFormat("'plots/%s.dat' index %d with %s pt 7 ps 0.8 lc %d title %s",
                                     stem, block, one_line ? "linespoints" : "points", color,
                                     GnuplotQuoted(label)));
    ++block;
    if (!failed.empty()) {
      absl::StrAppend(&data, failed, "\n\n");
      curves.push_back(
          absl::StrFormat("'plots/%s.dat' index %d with points pt 2 ps 1.6 lw 2 lc %d title %s",
                          stem, block, color, GnuplotQuoted(label + " failed")));
      ++block;
    }
  }
  if (absl::Status s = plot.WriteData(stem, data); !s.ok()) return s;
  plot.Figure(stem);
  absl::StrAppend(&plot.commands, axis.has_logspace() ? "set logscale x\n" : "unset logscale x\n",
                  "set xlabel ", GnuplotQuoted(name), "\nset ylabel ",
                  GnuplotQuoted(AxisLabel(plot.results, m)), "\nset title ",
                  GnuplotQuoted(absl::StrCat(plot.spec.name(), ": ", m, " against ", name)),
                  "\nplot ", absl::StrJoin(curves, ", \\\n     "), "\n");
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
  plot.Figure(stem);
  absl::StrAppend(
      &plot.commands, x_axis.has_logspace() ? "set logscale x\n" : "unset logscale x\n",
      y_axis.has_logspace() ? "set logscale y\n" : "unset logscale y\n", "set xlabel ",
      GnuplotQuoted(xn), "\nset ylabel ", GnuplotQuoted(yn), "\nset cblabel ",
      GnuplotQuoted(AxisLabel(plot.results, m)), "\nset title ",
      GnuplotQuoted(absl::StrCat(plot.spec.name(), ", ", label, ": ", m, " (×: the run failed)")),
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
// mixture of conditions the study tells apart.
absl::Status AddEcdf(StudyPlot& plot, const std::vector<std::string>& varying,
                     const std::vector<std::string>& grid_points, const std::string& m) {
  const std::string stem = absl::StrCat("ecdf_", Stem(m));
  std::string data;
  std::vector<std::string> curves;
  int block = 0, color = 0;  // the data file's blocks; the curves (with failed-only ones)
  for (const std::string& label : plot.labels) {
    for (const std::string& point : grid_points) {
      const std::string curve = point.empty() ? label : absl::StrCat(label, ", ", point);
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
      ++color;
      if (values.empty()) {  // every run failed: no curve, but the legend says so
        curves.push_back(
            absl::StrFormat("NaN with steps lw 1.5 lc %d title %s", color,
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
          "'plots/%s.dat' index %d with steps lw 1.5 lc %d title %s", stem, block, color,
          GnuplotQuoted(failed ? absl::StrFormat("%s (%d of %d failed)", curve, failed, finished)
                               : curve)));
      ++block;
    }
  }
  if (curves.empty()) return absl::OkStatus();
  if (absl::Status s = plot.WriteData(stem, data); !s.ok()) return s;
  plot.Figure(stem);
  // The legend under the plot: a curve per variant and grid point makes long names.
  absl::StrAppend(&plot.commands, "set key below left Left reverse\nset xlabel ",
                  GnuplotQuoted(AxisLabel(plot.results, m)),
                  "\nset ylabel 'fraction of runs'\nset yrange [0:1.05]\nset title ",
                  GnuplotQuoted(absl::StrCat(plot.spec.name(), ": ECDF of ", m)), "\nplot ",
                  absl::StrJoin(curves, ", \\\n     "),
                  "\nset yrange [*:*]\nset key outside right\n");
  return absl::OkStatus();
}

// Every figure of the study, appended to `plot`.
absl::Status AddFigures(StudyPlot& plot) {
  const std::vector<const v1::StudyAxis*> dimensions = Dimensions(plot.spec, plot.results);
  const bool sampled = IsMonteCarlo(plot.spec);
  const bool one_line = dimensions.size() == 1 && !sampled;
  for (const v1::StudyAxis* axis : dimensions) {
    for (const std::string& m : plot.metrics) {
      if (absl::Status s = AddMetricAgainstAxis(plot, *axis, m, one_line); !s.ok()) return s;
    }
  }
  plot.commands += "unset logscale x\n";
  if (dimensions.size() == 2 && plot.spec.combine() != v1::STUDY_COMBINE_ZIP && !sampled) {
    for (const std::string& label : plot.labels) {
      for (const std::string& m : plot.metrics) {
        if (absl::Status s = AddHeatmap(plot, *dimensions[0], *dimensions[1], label, m);
            !s.ok()) {
          return s;
        }
      }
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
absl::StatusOr<std::vector<std::string>> DrawScript(const std::string& dir, const StudyPlot& plot,
                                                    const std::vector<std::string>& formats) {
  std::vector<std::string> files;
  std::string script_text =
      "# armbench study figures; rerun with: gnuplot plot.gp (in this directory)\n";
  for (const std::string& format : formats) {
    // Each format's pass starts from the same settings, whatever the last figure left.
    absl::StrAppend(&script_text, "\nreset\n",
                    "set encoding utf8\nset grid\nset tics nomirror\nset border 3\n"
                    "set key outside right\n",
                    format == "svg"
                        ? "set terminal svg size 900,560 noenhanced font 'sans,11' "
                          "background '#ffffff'\n"
                        : "set terminal pngcairo size 900,560 noenhanced font 'sans,10'\n",
                    absl::StrReplaceAll(plot.commands, {{kExtension, format}}));
    for (const std::string& stem : plot.stems) {
      files.push_back((fs::path(dir) / absl::StrCat(stem, ".", format)).string());
    }
  }
  const std::string script = (fs::path(dir) / "plot.gp").string();
  if (auto s = WriteTextFile(script, script_text); !s.ok()) return s;
  // gnuplot runs in the output directory, so the script's relative paths hold.
  if (auto s = RunGnuplot(
          plot.plots.string(), "run.gp",
          absl::StrCat("cd ", GnuplotQuoted(fs::absolute(dir).string()), "\nload 'plot.gp'\n"));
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
  StudyPlot plot{spec, results, wanted.empty() ? StudyMetricNames(results) : wanted,
                 VariantLabels(spec), fs::path(dir) / "plots", "", {}};
  if (absl::Status s = CreateDirectories(plot.plots.string()); !s.ok()) return s;
  if (absl::Status s = AddFigures(plot); !s.ok()) return s;
  if (plot.stems.empty()) return std::vector<std::string>{};
  return DrawScript(dir, plot, formats);
}

}  // namespace armbench::client
