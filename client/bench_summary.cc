#include "client/bench_summary.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "client/manifest.h"
#include "config/scenario_file.h"

namespace armbench::client {
namespace {

namespace pb = google::protobuf;

pb::Value RunValue(const RunRecord& run) {
  pb::Value v;
  auto& f = *v.mutable_struct_value()->mutable_fields();
  f["end_reason"].set_string_value(EndReasonName(run.summary.reason()));
  f["end_time"].set_number_value(run.summary.end_time());
  f["detail"].set_string_value(run.summary.detail());
  auto& metrics = *f["metrics"].mutable_struct_value()->mutable_fields();
  for (const auto& [name, value] : run.summary.metrics()) {
    if (std::isfinite(value)) metrics[name].set_number_value(value);
  }
  return v;
}

// A run of the file: its label, end reason and metrics.
RunRecord RecordOf(const std::string& label, const pb::Value& run) {
  RunRecord record;
  record.label = label;
  const auto& f = run.struct_value().fields();
  v1::EndReason reason = v1::END_REASON_UNSPECIFIED;
  if (f.contains("end_reason")) {
    v1::EndReason_Parse("END_REASON_" + absl::AsciiStrToUpper(f.at("end_reason").string_value()),
                        &reason);
  }
  record.summary.set_reason(reason);
  if (f.contains("metrics")) {
    for (const auto& [metric, value] : f.at("metrics").struct_value().fields()) {
      if (value.has_number_value())
        (*record.summary.mutable_metrics())[metric] = value.number_value();
    }
  }
  return record;
}

}  // namespace

absl::StatusOr<BenchRuns> LoadBenchSummary(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("--baseline ", path, ": cannot read"));
  std::ostringstream text;
  text << in.rdbuf();
  pb::Struct root;
  if (!pb::util::JsonStringToMessage(text.str(), &root).ok() ||
      !root.fields().contains("cases")) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--baseline ", path, ": not a summary.json of `armbench bench --out` (no 'cases')"));
  }
  BenchRuns out;
  for (const auto& [name, c] : root.fields().at("cases").struct_value().fields()) {
    if (!c.struct_value().fields().contains("runs")) continue;
    for (const auto& [label, run] : c.struct_value().fields().at("runs").struct_value().fields()) {
      out[name][label] = RecordOf(label, run);
    }
  }
  return out;
}

BenchSummary::BenchSummary(const std::string& suite) {
  (*root_.mutable_fields())["suite"].set_string_value(suite);
  (*root_.mutable_fields())["cases"].mutable_struct_value();
}

void BenchSummary::AddCase(const std::string& name, const std::vector<RunRecord>& runs) {
  auto& cases = *(*root_.mutable_fields())["cases"].mutable_struct_value()->mutable_fields();
  auto& run_values = *(*cases[name].mutable_struct_value()->mutable_fields())["runs"]
                          .mutable_struct_value()
                          ->mutable_fields();
  for (const RunRecord& run : runs) run_values[run.label] = RunValue(run);
}

absl::StatusOr<std::string> BenchSummary::Write(const std::string& dir) const {
  if (absl::Status status = CreateDirectories(dir); !status.ok()) return status;
  auto json = config::MessageToJson(root_);
  if (!json.ok()) return json.status();
  const std::string path = dir + "/summary.json";
  std::ofstream(path, std::ios::trunc) << *json;
  return path;
}

}  // namespace armbench::client
