#include "client/summary.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/table.h"
#include "config/scenario_file.h"
#include "sim/metrics.h"

namespace armbench::client {

using config::MessageToJson;
namespace {

namespace pb = google::protobuf;

// The definition of `name` in the first run's header that has one: the server's metric table
// (RunHeader.metrics) is the only source of units, directions and definitions.
const v1::MetricInfo* FindMetric(const std::vector<RunRecord>& runs, std::string_view name) {
  for (const RunRecord& r : runs) {
    for (const v1::MetricInfo& info : r.header.metrics()) {
      if (info.name() == name) return &info;
    }
  }
  return nullptr;
}

pb::Value Number(double x) {
  pb::Value v;
  if (std::isfinite(x)) {
    v.set_number_value(x);
  } else {
    v.set_null_value(pb::NULL_VALUE);
  }
  return v;
}
pb::Value Text(const std::string& s) {
  pb::Value v;
  v.set_string_value(s);
  return v;
}

absl::StatusOr<pb::Value> MessageValue(const pb::Message& message) {
  auto json = MessageToJson(message, /*pretty=*/false);
  if (!json.ok()) return json.status();
  pb::Value value;
  if (!pb::util::JsonStringToMessage(*json, &value).ok()) {
    return absl::InternalError("cannot convert the scenario to JSON");
  }
  return value;
}

absl::StatusOr<pb::Struct> RunStruct(const RunRecord& run, const std::string& csv_relative,
                                     const std::string& tail_relative) {
  pb::Struct out;
  auto& f = *out.mutable_fields();
  const v1::RunSummary& s = run.summary;
  f["label"] = Text(run.label);
  f["controller"] = Text(ControllerName(run.header.scenario().controller()));
  f["preset"] = Text(run.header.scenario().preset());
  f["run_id"] = Text(run.header.run_id());
  f["server_version"] = Text(run.header.server_version());
  f["end_reason"] = Text(EndReasonName(s.reason()));
  f["detail"] = Text(s.detail());
  f["diverged_signal"] = Text(s.diverged_signal());
  f["end_time"] = Number(s.end_time());
  f["steps"] = Number(static_cast<double>(s.steps()));
  f["samples"] = Number(static_cast<double>(s.samples()));
  f["tail_samples"] = Number(static_cast<double>(s.tail_samples()));
  f["wall_time_s"] = Number(s.wall_time_s());
  // Whether the stream delivered the run whole; when not, why (the summary is then the client's
  // unless the server's came first).
  f["stream"] = Text(StreamEndName(run.stream_end));
  f["stream_error"] = Text(run.stream_error);
  f["fault_time"] = s.has_fault_time() ? Number(s.fault_time()) : Number(NAN);
  // A stopped run's metrics cover [0, end_time) only: said next to them, never mixed in.
  f["metrics_partial"].set_bool_value(s.partial_metrics());
  pb::ListValue* window = f["metrics_window"].mutable_list_value();
  *window->add_values() = Number(0.0);
  *window->add_values() = Number(s.end_time());
  pb::Struct undefined;
  for (const auto& [name, reason] : s.undefined_metrics()) {
    (*undefined.mutable_fields())[name] = Text(reason);
  }
  *f["undefined_metrics"].mutable_struct_value() = std::move(undefined);
  pb::Struct metrics;
  for (const std::string& name : MetricRows({run})) {
    const auto it = s.metrics().find(name);
    if (it != s.metrics().end()) (*metrics.mutable_fields())[name] = Number(it->second);
  }
  *f["metrics"].mutable_struct_value() = std::move(metrics);
  auto scenario = MessageValue(run.header.scenario());
  if (!scenario.ok()) return scenario.status();
  f["scenario"] = std::move(*scenario);
  f["trajectory"] = csv_relative.empty() ? Number(NAN) : Text(csv_relative);
  // A diverged run's last steps at full rate (divergence_tail.csv); null when none.
  if (tail_relative.empty()) {
    f["divergence_tail"].set_null_value(pb::NULL_VALUE);
  } else {
    f["divergence_tail"] = Text(tail_relative);
  }
  return out;
}

absl::Status WriteJson(const std::string& path, const pb::Struct& root) {
  auto json = MessageToJson(root, /*pretty=*/true);
  if (!json.ok()) return json.status();
  std::error_code ec;
  const auto dir = std::filesystem::path(path).parent_path();
  if (!dir.empty()) std::filesystem::create_directories(dir, ec);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << *json;
  if (json->empty() || json->back() != '\n') out << '\n';
  if (!out) return absl::PermissionDeniedError(absl::StrCat(path, ": cannot write"));
  return absl::OkStatus();
}

std::string Relative(const std::string& path, const std::string& base_dir) {
  if (path.empty()) return "";
  std::error_code ec;
  auto rel = std::filesystem::relative(path, base_dir, ec);
  return ec ? path : rel.string();
}

}  // namespace

std::string MetricUnit(const std::vector<RunRecord>& runs, std::string_view metric) {
  const v1::MetricInfo* info = FindMetric(runs, metric);
  return info != nullptr ? info->unit() : "";
}

bool LowerIsBetter(const std::vector<RunRecord>& runs, std::string_view metric) {
  const v1::MetricInfo* info = FindMetric(runs, metric);
  return info != nullptr && info->lower_is_better();
}

bool IsKnownMetric(std::string_view metric) { return sim::IsKnownMetricName(metric); }

std::vector<std::string> KnownMetrics() { return sim::KnownMetricNames(); }

std::vector<std::string> MetricRows(const std::vector<RunRecord>& runs) {
  std::vector<std::string> rows;
  const auto listed = [&](const std::string& name) {
    return std::find(rows.begin(), rows.end(), name) != rows.end();
  };
  const auto present = [&](const std::string& name) {
    return std::any_of(runs.begin(), runs.end(), [&](const RunRecord& r) {
      return r.summary.metrics().contains(name);
    });
  };
  // The headers' order (the first run's table, then what later runs' controllers add).
  for (const RunRecord& r : runs) {
    for (const v1::MetricInfo& info : r.header.metrics()) {
      if (!listed(info.name()) && present(info.name())) rows.push_back(info.name());
    }
  }
  // A metric no header defines (a server that does not publish its table) goes last, sorted.
  std::vector<std::string> extra;
  for (const RunRecord& r : runs) {
    for (const auto& [name, value] : r.summary.metrics()) {
      if (!listed(name) && std::find(extra.begin(), extra.end(), name) == extra.end()) {
        extra.push_back(name);
      }
    }
  }
  std::sort(extra.begin(), extra.end());
  rows.insert(rows.end(), extra.begin(), extra.end());
  return rows;
}

std::vector<std::string> BestRuns(const std::vector<RunRecord>& runs, const std::string& metric) {
  if (!LowerIsBetter(runs, metric)) return {};
  std::vector<std::pair<std::string, double>> defined;
  for (const RunRecord& r : runs) {
    if (r.summary.reason() != v1::END_REASON_COMPLETED) continue;
    const auto it = r.summary.metrics().find(metric);
    if (it == r.summary.metrics().end() || !std::isfinite(it->second)) continue;
    defined.emplace_back(r.label, it->second);
  }
  if (defined.size() < 2) return {};
  double best_value = defined.front().second;
  for (const auto& [label, value] : defined) best_value = std::min(best_value, value);
  std::vector<std::string> best;
  for (const auto& [label, value] : defined) {
    if (value == best_value) best.push_back(label);
  }
  if (best.size() == defined.size()) return {};  // all tie: nothing to choose between
  return best;
}

absl::Status WriteRunSummary(const std::string& path, const RunRecord& run,
                             double client_wall_time_s) {
  const std::string base = std::filesystem::path(path).parent_path().string();
  auto root = RunStruct(run, Relative(run.csv_path, base.empty() ? "." : base),
                        Relative(run.tail_csv_path, base.empty() ? "." : base));
  if (!root.ok()) return root.status();
  (*root->mutable_fields())["client_wall_time_s"] = Number(client_wall_time_s);
  return WriteJson(path, *root);
}

absl::Status WriteCompareSummary(const std::string& path, const std::string& preset,
                                 const std::vector<RunRecord>& runs, double client_wall_time_s,
                                 StreamEnd stream, const std::string& stream_error) {
  const std::string base = std::filesystem::path(path).parent_path().string();
  pb::Struct root;
  auto& f = *root.mutable_fields();
  f["preset"] = Text(preset);
  f["stream"] = Text(StreamEndName(stream));
  f["stream_error"] = Text(stream_error);
  f["client_wall_time_s"] = Number(client_wall_time_s);
  pb::ListValue* labels = f["controllers"].mutable_list_value();
  pb::Struct* by_label = f["runs"].mutable_struct_value();
  for (const RunRecord& run : runs) {
    *labels->add_values() = Text(run.label);
    auto one = RunStruct(run, Relative(run.csv_path, base.empty() ? "." : base),
                         Relative(run.tail_csv_path, base.empty() ? "." : base));
    if (!one.ok()) return one.status();
    *(*by_label->mutable_fields())[run.label].mutable_struct_value() = std::move(*one);
  }
  pb::Struct* best = f["best"].mutable_struct_value();
  for (const std::string& metric : MetricRows(runs)) {
    const std::vector<std::string> tied = BestRuns(runs, metric);
    if (tied.empty()) continue;
    pb::ListValue* list = (*best->mutable_fields())[metric].mutable_list_value();
    for (const std::string& label : tied) *list->add_values() = Text(label);
  }
  return WriteJson(path, root);
}

absl::Status WriteStreamFailureSummary(const std::string& path, StreamEnd stream,
                                       const std::string& stream_error) {
  pb::Struct root;
  auto& f = *root.mutable_fields();
  f["stream"] = Text(StreamEndName(stream));
  f["stream_error"] = Text(stream_error);
  return WriteJson(path, root);
}

std::string DescribeRun(const RunRecord& run) {
  const v1::RunSummary& s = run.summary;
  return absl::StrFormat("%s: %s at t = %g s, %d steps, %d samples, %.2f s wall%s", run.label,
                         EndReasonName(s.reason()), s.end_time(), s.steps(), s.samples(),
                         s.wall_time_s(), s.detail().empty() ? "" : absl::StrCat(" (", s.detail(), ")"));
}

std::string FormatMetricsTable(const std::vector<RunRecord>& runs) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> head = {"metric"};
  // A stopped run's column says its metrics' window: they are not comparable with the others.
  for (const RunRecord& r : runs) {
    head.push_back(r.summary.partial_metrics()
                       ? absl::StrFormat("%s [0, %.3g s)  ", r.label, r.summary.end_time())
                       : r.label + "  ");
  }
  rows.push_back(head);
  {
    std::vector<std::string> row = {"end reason"};
    for (const RunRecord& r : runs) row.push_back(EndReasonName(r.summary.reason()) + "  ");
    rows.push_back(row);
  }
  bool any_best = false;
  for (const std::string& metric : MetricRows(runs)) {
    const std::string unit = MetricUnit(runs, metric);
    std::vector<std::string> row = {unit.empty() ? metric : absl::StrCat(metric, " [", unit, "]")};
    // The runs BestRuns names (every one tied with the best; none when all tie), as summary.json.
    const std::vector<std::string> best = BestRuns(runs, metric);
    const auto is_best = [&best](const RunRecord& r) {
      return std::find(best.begin(), best.end(), r.label) != best.end();
    };
    // 4 significant digits, more when a starred value and an unstarred one would print the same
    // (a star between equal-looking numbers is no ranking a reader can check).
    const auto text = [&](const RunRecord& r, int digits) {
      const auto it = r.summary.metrics().find(metric);
      return it == r.summary.metrics().end() ? std::string("-")
                                             : absl::StrFormat("%.*g", digits, it->second);
    };
    int digits = 4;
    const auto looks_tied = [&] {
      for (const RunRecord& a : runs) {
        for (const RunRecord& b : runs) {
          if (is_best(a) && !is_best(b) && text(a, digits) == text(b, digits)) return true;
        }
      }
      return false;
    };
    while (digits < 17 && looks_tied()) ++digits;
    for (const RunRecord& r : runs) {
      std::string cell = text(r, digits);
      if (is_best(r)) {
        cell += " *";
        any_best = true;
      } else {
        cell += "  ";
      }
      row.push_back(cell);
    }
    rows.push_back(row);
  }
  {
    std::vector<std::string> row = {"wall time [s]"};
    for (const RunRecord& r : runs) row.push_back(absl::StrFormat("%.3g  ", r.summary.wall_time_s()));
    rows.push_back(row);
  }
  TableStyle style;
  style.right_align_after_first = true;
  style.rule_after_header = true;
  std::string out = FormatTable(rows, style);
  for (const RunRecord& r : runs) {
    if (!r.summary.detail().empty()) out += absl::StrCat(r.label, ": ", r.summary.detail(), "\n");
  }
  if (any_best) out += "* best of the row (lower is better; completed runs only)\n";
  return out;
}

}  // namespace armbench::client
