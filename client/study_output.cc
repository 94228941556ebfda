#include "client/study_output.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "client/plots.h"
#include "client/runner.h"
#include "client/study_spec.h"
#include "client/summary.h"
#include "config/scenario_file.h"

namespace armbench::client {

using config::MessageToJson;
namespace {

namespace pb = google::protobuf;

// RFC 4180: a field with a comma, quote or newline is quoted, quotes doubled.
std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string Num(double x) { return std::isfinite(x) ? FormatNumber(x) : ""; }

pb::Value Number(double x) {
  pb::Value v;
  if (std::isfinite(x)) {
    v.set_number_value(x);
  } else {
    v.set_null_value(pb::NULL_VALUE);
  }
  return v;
}

absl::Status WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) return absl::PermissionDeniedError(absl::StrCat(path, ": cannot write"));
  return absl::OkStatus();
}

std::optional<double> Metric(const v1::SweepResponse& r, const std::string& name) {
  const auto it = r.summary().metrics().find(name);
  if (it == r.summary().metrics().end()) return std::nullopt;
  return it->second;
}

std::optional<double> ParseNumber(const std::string& text) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return v;
}

// A run's value of the coordinate `name` as written ("" when it has none).
std::string CoordinateText(const v1::SweepResponse& r, const std::string& name) {
  for (const v1::StudyCoordinate& c : r.coordinates()) {
    if (c.name() == name) return c.value();
  }
  return "";
}

// The same as a number; nullopt when it has none or it is not one.
std::optional<double> Coordinate(const v1::SweepResponse& r, const std::string& name) {
  return ParseNumber(CoordinateText(r, name));
}

std::string AxisName(const v1::StudyAxis& axis) {
  return axis.name().empty() ? axis.paths(0) : axis.name();
}

// The names of the grid axes whose value varies among the results.
std::vector<std::string> VaryingAxes(const v1::StudySpec& spec,
                                     const std::vector<v1::SweepResponse>& results) {
  std::vector<std::string> varying;
  for (const v1::StudyAxis& axis : spec.axes()) {
    std::set<std::string> values;
    for (const v1::SweepResponse& r : results) values.insert(CoordinateText(r, AxisName(axis)));
    if (values.size() > 1) varying.push_back(AxisName(axis));
  }
  return varying;
}

// A run's grid point: its values of the varying axes ("polarity=negative, k=2"; "" for none).
std::string GridPoint(const v1::SweepResponse& r, const std::vector<std::string>& varying) {
  std::vector<std::string> parts;
  for (const std::string& name : varying) {
    parts.push_back(absl::StrCat(name, "=", CoordinateText(r, name)));
  }
  return absl::StrJoin(parts, ", ");
}

// The grid points of the results, in the order they first show them.
std::vector<std::string> GridPoints(const std::vector<v1::SweepResponse>& results,
                                    const std::vector<std::string>& varying) {
  std::vector<std::string> points;
  for (const v1::SweepResponse& r : results) {
    const std::string point = GridPoint(r, varying);
    if (std::find(points.begin(), points.end(), point) == points.end()) points.push_back(point);
  }
  return points;
}

bool IsMonteCarlo(const v1::StudySpec& spec) {
  return spec.has_monte_carlo() && spec.monte_carlo().samples() > 1;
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
      const auto x = Coordinate(r, AxisName(axis));
      numeric = numeric && x.has_value();
      if (x) values.insert(*x);
    }
    if (numeric && values.size() > 1) out.push_back(&axis);
  }
  return out;
}

std::vector<std::string> Labels(const v1::StudySpec& spec) {
  std::vector<std::string> labels;
  for (const v1::StudyVariant& v : StudyVariants(spec)) labels.push_back(v.label());
  return labels;
}

// A name usable in a file name.
std::string Stem(const std::string& name) {
  std::string out;
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) || c == '_' ? c : '_';
  return out;
}

std::string Quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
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

}  // namespace

absl::StatusOr<std::unique_ptr<StudyResults>> StudyResults::Open(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return absl::PermissionDeniedError(absl::StrCat(dir, ": ", ec.message()));
  std::unique_ptr<StudyResults> results(new StudyResults());
  results->path_ = (std::filesystem::path(dir) / "results.jsonl").string();
  bool ends_with_newline = true;
  {
    std::ifstream in(results->path_, std::ios::binary);
    std::string line;
    while (std::getline(in, line)) {
      ends_with_newline = !in.eof();
      if (line.empty()) continue;
      v1::SweepResponse r;
      if (!pb::util::JsonStringToMessage(line, &r).ok() || r.key().empty()) {
        ++results->skipped_lines_;
        continue;
      }
      results->done_[r.key()] = std::move(r);
    }
  }
  results->out_ = std::make_unique<std::ofstream>(results->path_, std::ios::binary | std::ios::app);
  if (!*results->out_) {
    return absl::PermissionDeniedError(absl::StrCat(results->path_, ": cannot write"));
  }
  if (!ends_with_newline) *results->out_ << '\n';  // after a line cut off by a crash
  return results;
}

const v1::SweepResponse* StudyResults::Find(const std::string& key) const {
  const auto it = done_.find(key);
  return it == done_.end() ? nullptr : &it->second;
}

absl::Status StudyResults::Append(const v1::SweepResponse& response) {
  auto json = MessageToJson(response, /*pretty=*/false);
  if (!json.ok()) return json.status();
  *out_ << *json << '\n';
  out_->flush();
  if (!*out_) return absl::PermissionDeniedError(absl::StrCat(path_, ": cannot write"));
  done_[response.key()] = response;
  return absl::OkStatus();
}

std::vector<v1::SweepResponse> OrderedResults(const std::vector<v1::SweepRun>& runs,
                                              const StudyResults& results) {
  std::vector<v1::SweepResponse> out;
  for (const v1::SweepRun& run : runs) {
    const v1::SweepResponse* r = results.Find(run.key());
    if (r == nullptr) continue;
    v1::SweepResponse copy = *r;
    copy.set_point(run.point());
    copy.set_variant(run.variant());
    *copy.mutable_coordinates() = run.coordinates();
    out.push_back(std::move(copy));
  }
  return out;
}

std::vector<std::string> StudyMetricNames(const std::vector<v1::SweepResponse>& results) {
  std::vector<RunRecord> records;
  for (const v1::SweepResponse& r : results) {
    RunRecord record;
    record.header = r.header();
    record.summary = r.summary();
    records.push_back(std::move(record));
  }
  return MetricRows(records);
}

double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return NAN;
  const double h = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

Aggregate Aggregated(std::vector<double> values) {
  Aggregate a;
  a.n = static_cast<int>(values.size());
  if (values.empty()) {
    a.mean = a.std = a.min = a.p5 = a.median = a.p95 = a.max = NAN;
    return a;
  }
  std::sort(values.begin(), values.end());
  double sum = 0;
  for (double v : values) sum += v;
  a.mean = sum / a.n;
  double ss = 0;
  for (double v : values) ss += (v - a.mean) * (v - a.mean);
  a.std = a.n > 1 ? std::sqrt(ss / (a.n - 1)) : 0.0;
  a.min = values.front();
  a.max = values.back();
  a.p5 = Quantile(values, 0.05);
  a.median = Quantile(values, 0.5);
  a.p95 = Quantile(values, 0.95);
  return a;
}

absl::Status WriteStudyCsv(const std::string& path, const v1::StudySpec& spec,
                           const std::vector<v1::SweepResponse>& results) {
  const std::vector<std::string> coordinates = CoordinateNames(spec);
  const std::vector<std::string> metrics = StudyMetricNames(results);
  // kResultColumns around the coordinates and the metrics.
  std::vector<std::string> header = {std::string(kResultColumns[0]), std::string(kResultColumns[1])};
  header.insert(header.end(), coordinates.begin(), coordinates.end());
  for (std::size_t i = 2; i + 1 < kResultColumns.size(); ++i) header.emplace_back(kResultColumns[i]);
  header.insert(header.end(), metrics.begin(), metrics.end());
  header.emplace_back(kResultColumns.back());
  std::string text;
  for (std::size_t i = 0; i < header.size(); ++i) {
    absl::StrAppend(&text, i ? "," : "", CsvField(header[i]));
  }
  text += '\n';
  for (const v1::SweepResponse& r : results) {
    const v1::RunSummary& s = r.summary();
    std::vector<std::string> row = {absl::StrCat(r.point()), r.variant()};
    for (const std::string& name : coordinates) row.push_back(CoordinateText(r, name));
    row.push_back(EndReasonName(s.reason()));
    row.push_back(Num(s.end_time()));
    row.push_back(s.has_fault_time() ? Num(s.fault_time()) : "");
    row.push_back(absl::StrCat(s.steps()));
    row.push_back(Num(s.wall_time_s()));
    for (const std::string& m : metrics) {
      const auto v = Metric(r, m);
      row.push_back(v ? Num(*v) : "");
    }
    row.push_back(s.detail());
    for (std::size_t i = 0; i < row.size(); ++i) absl::StrAppend(&text, i ? "," : "", CsvField(row[i]));
    text += '\n';
  }
  return WriteText(path, text);
}

// A variant's counts and metric statistics over its results (those `in` selects; all when
// null). `runs` counts the planned runs: all of the variant's, or, with `in`, the finished ones
// selected (a run not yet finished has no grid point to select it by).
pb::Struct RunStats(const std::vector<std::string>& metrics, const std::string& label,
                    const std::vector<v1::SweepRun>& runs,
                    const std::vector<v1::SweepResponse>& results,
                    const std::function<bool(const v1::SweepResponse&)>& in) {
  int total = 0, completed = 0, diverged = 0, finished = 0;
  if (!in) {
    for (const v1::SweepRun& run : runs) total += run.variant() == label ? 1 : 0;
  }
  std::map<std::string, std::vector<double>> values;
  for (const v1::SweepResponse& r : results) {
    if (r.variant() != label || (in && !in(r))) continue;
    ++finished;
    if (r.summary().reason() == v1::END_REASON_DIVERGED) ++diverged;
    if (r.summary().reason() != v1::END_REASON_COMPLETED) continue;
    ++completed;
    for (const std::string& m : metrics) {
      if (const auto v = Metric(r, m)) values[m].push_back(*v);
    }
  }
  if (in) total = finished;
  pb::Struct v;
  auto& vf = *v.mutable_fields();
  vf["runs"] = Number(total);
  vf["finished"] = Number(finished);
  vf["completed"] = Number(completed);
  vf["diverged"] = Number(diverged);
  // Of the finished runs, the share that did not complete.
  vf["failure_rate"] =
      Number(finished ? static_cast<double>(finished - completed) / finished : NAN);
  pb::Struct* by_metric = vf["metrics"].mutable_struct_value();
  for (const std::string& m : metrics) {
    const Aggregate a = Aggregated(values[m]);
    pb::Struct s;
    auto& sf = *s.mutable_fields();
    sf["n"] = Number(a.n);
    sf["mean"] = Number(a.mean);
    sf["std"] = Number(a.std);
    sf["min"] = Number(a.min);
    sf["p5"] = Number(a.p5);
    sf["median"] = Number(a.median);
    sf["p95"] = Number(a.p95);
    sf["max"] = Number(a.max);
    *(*by_metric->mutable_fields())[m].mutable_struct_value() = std::move(s);
  }
  return v;
}

absl::Status WriteStudySummary(const std::string& path, const v1::StudySpec& spec,
                               const std::vector<v1::SweepRun>& runs,
                               const std::vector<v1::SweepResponse>& results) {
  pb::Struct root;
  auto& f = *root.mutable_fields();
  f["study"].set_string_value(spec.name());
  f["runs"] = Number(static_cast<double>(runs.size()));
  f["finished"] = Number(static_cast<double>(results.size()));
  pb::ListValue* names = f["coordinates"].mutable_list_value();
  for (const std::string& n : CoordinateNames(spec)) names->add_values()->set_string_value(n);
  const std::vector<std::string> metrics = StudyMetricNames(results);
  pb::Struct* variants = f["variants"].mutable_struct_value();
  // A Monte Carlo study over a grid: each variant's counts and statistics per grid point too, so
  // that a rate or a mean is not only a mixture of conditions the grid tells apart.
  const std::vector<std::string> varying =
      IsMonteCarlo(spec) ? VaryingAxes(spec, results) : std::vector<std::string>{};
  for (const std::string& label : Labels(spec)) {
    pb::Struct v = RunStats(metrics, label, runs, results, nullptr);
    if (!varying.empty()) {
      pb::Struct* by_point = (*v.mutable_fields())["by_grid_point"].mutable_struct_value();
      for (const std::string& point : GridPoints(results, varying)) {
        const auto in_point = [&](const v1::SweepResponse& r) {
          return GridPoint(r, varying) == point;
        };
        *(*by_point->mutable_fields())[point].mutable_struct_value() =
            RunStats(metrics, label, runs, results, in_point);
      }
    }
    *(*variants->mutable_fields())[label].mutable_struct_value() = std::move(v);
  }
  auto json = MessageToJson(root, /*pretty=*/true);
  if (!json.ok()) return json.status();
  return WriteText(path, *json + (json->empty() || json->back() != '\n' ? "\n" : ""));
}

absl::StatusOr<std::vector<std::string>> WriteStudyFigures(
    const std::string& dir, const v1::StudySpec& spec,
    const std::vector<v1::SweepResponse>& results, const std::vector<std::string>& wanted,
    const std::vector<std::string>& formats) {
  const std::string gnuplot = FindGnuplot();
  if (gnuplot.empty()) return absl::NotFoundError("gnuplot not found");
  const std::filesystem::path plots = std::filesystem::path(dir) / "plots";
  std::error_code ec;
  std::filesystem::create_directories(plots, ec);
  if (ec) return absl::PermissionDeniedError(absl::StrCat(plots.string(), ": ", ec.message()));
  std::vector<std::string> metrics = wanted.empty() ? StudyMetricNames(results) : wanted;
  const std::vector<std::string> labels = Labels(spec);
  // The figures once, their outputs named with kExtension, repeated per format at the end.
  constexpr absl::string_view kExtension = "@FORMAT@";
  std::string g;
  std::vector<std::string> stems;
  const auto figure = [&](const std::string& stem) {
    stems.push_back(stem);
    absl::StrAppend(&g, "\nset output ", Quoted(absl::StrCat(stem, ".", kExtension)), "\n");
  };
  const auto completed = [](const v1::SweepResponse& r) {
    return r.summary().reason() == v1::END_REASON_COMPLETED;
  };

  // A metric against each dimension, per variant; failed runs as × at the lowest value. Lines
  // join the points only when the axis is the study's one dimension.
  const std::vector<const v1::StudyAxis*> dimensions = Dimensions(spec, results);
  const bool sampled = IsMonteCarlo(spec);
  const bool one_line = dimensions.size() == 1 && !sampled;
  for (const v1::StudyAxis* dimension : dimensions) {
    const v1::StudyAxis& axis = *dimension;
    const std::string name = AxisName(axis);
    for (const std::string& m : metrics) {
      const std::string stem = absl::StrCat(Stem(m), "_vs_", Stem(name));
      std::string data;
      double lowest = INFINITY;
      for (const v1::SweepResponse& r : results) {
        if (const auto v = Metric(r, m); v && completed(r)) lowest = std::min(lowest, *v);
      }
      if (!std::isfinite(lowest)) continue;
      std::vector<std::string> plot;
      int block = 0, color = 0;
      for (const std::string& label : labels) {
        ++color;
        std::string ok, failed;
        for (const v1::SweepResponse& r : results) {
          if (r.variant() != label) continue;
          const double x = *Coordinate(r, name);
          const auto v = Metric(r, m);
          if (completed(r) && v) {
            absl::StrAppend(&ok, FormatNumber(x), " ", FormatNumber(*v), "\n");
          } else {
            absl::StrAppend(&failed, FormatNumber(x), " ", FormatNumber(lowest), "\n");
          }
        }
        absl::StrAppend(&data, ok.empty() ? "nan nan\n" : ok, "\n\n");
        plot.push_back(absl::StrFormat(
            "'plots/%s.dat' index %d with %s pt 7 ps 0.8 lc %d title %s", stem, block,
            one_line ? "linespoints" : "points", color, Quoted(label)));
        ++block;
        if (!failed.empty()) {
          absl::StrAppend(&data, failed, "\n\n");
          plot.push_back(absl::StrFormat(
              "'plots/%s.dat' index %d with points pt 2 ps 1.6 lw 2 lc %d title %s", stem, block,
              color, Quoted(label + " failed")));
          ++block;
        }
      }
      if (auto s = WriteText((plots / (stem + ".dat")).string(), data); !s.ok()) return s;
      figure(stem);
      absl::StrAppend(&g, axis.has_logspace() ? "set logscale x\n" : "unset logscale x\n",
                      "set xlabel ", Quoted(name), "\nset ylabel ", Quoted(AxisLabel(results, m)),
                      "\nset title ", Quoted(absl::StrCat(spec.name(), ": ", m, " against ", name)),
                      "\nplot ", absl::StrJoin(plot, ", \\\n     "), "\n");
    }
  }
  g += "unset logscale x\n";

  // A map per variant and metric for a 2-D product grid without sampling: each run a square at
  // its (x, y) coloured by its value, each failed run a ×, so that every value is seen (pm3d's
  // cells would colour (n−1)·(m−1) cells by one corner each and hide the rest).
  if (dimensions.size() == 2 && spec.combine() != v1::STUDY_COMBINE_ZIP && !sampled) {
    const v1::StudyAxis& x_axis = *dimensions[0];
    const v1::StudyAxis& y_axis = *dimensions[1];
    const std::string xn = AxisName(x_axis), yn = AxisName(y_axis);
    for (const std::string& label : labels) {
      for (const std::string& m : metrics) {
        std::string ok, failed;
        for (const v1::SweepResponse& r : results) {
          if (r.variant() != label) continue;
          const double x = *Coordinate(r, xn), y = *Coordinate(r, yn);
          if (const auto v = Metric(r, m); v && completed(r)) {
            absl::StrAppend(&ok, FormatNumber(x), " ", FormatNumber(y), " ", FormatNumber(*v),
                            "\n");
          } else {
            absl::StrAppend(&failed, FormatNumber(x), " ", FormatNumber(y), "\n");
          }
        }
        if (ok.empty()) continue;
        const std::string stem = absl::StrCat("heatmap_", Stem(m), "_", Stem(label));
        if (auto s = WriteText((plots / (stem + ".dat")).string(),
                               absl::StrCat(ok, "\n\n", failed.empty() ? "nan nan\n" : failed));
            !s.ok()) {
          return s;
        }
        figure(stem);
        absl::StrAppend(
            &g, x_axis.has_logspace() ? "set logscale x\n" : "unset logscale x\n",
            y_axis.has_logspace() ? "set logscale y\n" : "unset logscale y\n", "set xlabel ",
            Quoted(xn), "\nset ylabel ", Quoted(yn), "\nset cblabel ",
            Quoted(AxisLabel(results, m)), "\nset title ",
            Quoted(absl::StrCat(spec.name(), ", ", label, ": ", m, " (×: the run failed)")),
            "\nset offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05\n"
            "plot 'plots/", stem, ".dat' index 0 using 1:2:3 with points pt 5 ps 3 lc palette "
            "notitle, \\\n     'plots/", stem,
            ".dat' index 1 using 1:2 with points pt 2 ps 2 lw 2 lc rgb 'black' notitle\n"
            "set offsets 0, 0, 0, 0\nunset logscale x\nunset logscale y\n");
      }
    }
  }

  // ECDFs of each metric for Monte Carlo studies: one curve per variant and grid point (the
  // values of the grid axes that vary, "polarity=negative"), so that a distribution is never a
  // mixture of conditions the study tells apart.
  if (sampled) {
    const std::vector<std::string> varying = VaryingAxes(spec, results);
    const std::vector<std::string> grid_points = GridPoints(results, varying);
    for (const std::string& m : metrics) {
      const std::string stem = absl::StrCat("ecdf_", Stem(m));
      std::string data;
      std::vector<std::string> plot;
      int block = 0, color = 0;  // the data file's blocks; the curves (with failed-only ones)
      for (const std::string& label : labels) {
        for (const std::string& point : grid_points) {
          const std::string curve = point.empty() ? label : absl::StrCat(label, ", ", point);
          std::vector<double> values;
          int failed = 0, finished = 0;
          for (const v1::SweepResponse& r : results) {
            if (r.variant() != label || GridPoint(r, varying) != point) continue;
            ++finished;
            const auto v = Metric(r, m);
            if (completed(r) && v) {
              values.push_back(*v);
            } else {
              ++failed;
            }
          }
          if (finished == 0) continue;
          ++color;
          if (values.empty()) {  // every run failed: no curve, but the legend says so
            plot.push_back(absl::StrFormat("NaN with steps lw 1.5 lc %d title %s", color,
                                           Quoted(absl::StrFormat("%s (all %d failed)", curve,
                                                                  finished))));
            continue;
          }
          std::sort(values.begin(), values.end());
          // The share of all finished runs at or below each value: failures keep it below 1.
          for (std::size_t i = 0; i < values.size(); ++i) {
            absl::StrAppend(&data, FormatNumber(values[i]), " ",
                            FormatNumber(static_cast<double>(i + 1) / finished), "\n");
          }
          data += "\n\n";
          plot.push_back(absl::StrFormat(
              "'plots/%s.dat' index %d with steps lw 1.5 lc %d title %s", stem, block, color,
              Quoted(failed ? absl::StrFormat("%s (%d of %d failed)", curve, failed, finished)
                            : curve)));
          ++block;
        }
      }
      if (plot.empty()) continue;
      if (auto s = WriteText((plots / (stem + ".dat")).string(), data); !s.ok()) return s;
      figure(stem);
      // The legend under the plot: a curve per variant and grid point makes long names.
      absl::StrAppend(&g, "set key below left Left reverse\nset xlabel ",
                      Quoted(AxisLabel(results, m)),
                      "\nset ylabel 'fraction of runs'\nset yrange [0:1.05]\nset title ",
                      Quoted(absl::StrCat(spec.name(), ": ECDF of ", m)), "\nplot ",
                      absl::StrJoin(plot, ", \\\n     "),
                      "\nset yrange [*:*]\nset key outside right\n");
    }
  }
  std::vector<std::string> files;
  if (stems.empty()) return files;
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
                    absl::StrReplaceAll(g, {{kExtension, format}}));
    for (const std::string& stem : stems) {
      files.push_back((std::filesystem::path(dir) / absl::StrCat(stem, ".", format)).string());
    }
  }
  const std::string script = (std::filesystem::path(dir) / "plot.gp").string();
  if (auto s = WriteText(script, script_text); !s.ok()) return s;
  // gnuplot runs in the output directory, so the script's relative paths hold.
  if (auto s = RunGnuplot(plots.string(), "run.gp",
                          absl::StrCat("cd ", Quoted(std::filesystem::absolute(dir).string()),
                                       "\nload 'plot.gp'\n"));
      !s.ok()) {
    return s;
  }
  return files;
}

}  // namespace armbench::client
