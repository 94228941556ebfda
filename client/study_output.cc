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
#include "client/manifest.h"
#include "client/runner.h"
#include "client/study_axes.h"
#include "client/study_spec.h"
#include "client/summary.h"
#include "config/scenario_file.h"

namespace armbench::client {

using config::MessageToJson;
// RFC 4180 (study_output.h): a field with a comma, quote or newline is quoted, quotes doubled.
std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

namespace {

namespace pb = google::protobuf;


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
      const auto v = RunMetric(r, m);
      row.push_back(v ? Num(*v) : "");
    }
    row.push_back(s.detail());
    for (std::size_t i = 0; i < row.size(); ++i) absl::StrAppend(&text, i ? "," : "", CsvField(row[i]));
    text += '\n';
  }
  return WriteTextFile(path, text);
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
      if (const auto v = RunMetric(r, m)) values[m].push_back(*v);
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
  for (const std::string& label : VariantLabels(spec)) {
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
  return WriteTextFile(path, *json + (json->empty() || json->back() != '\n' ? "\n" : ""));
}

}  // namespace armbench::client
