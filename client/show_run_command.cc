#include "client/show_run_command.h"

#include <cstdio>
#include <filesystem>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/runner.h"
#include "client/stored_runs.h"
#include "client/summary.h"
#include "client/table.h"
#include "client/trajectory_csv.h"

namespace armbench::client {
namespace {

// The stored run as the record `run` and `compare` keep of a streamed one.
RunRecord RecordOf(const v1::GetRunResponse& stored) {
  RunRecord record;
  record.label = stored.entry().label();
  record.header = stored.header();
  record.summary = stored.summary();
  record.has_summary = true;
  return record;
}

std::string Description(const v1::GetRunResponse& stored) {
  const v1::StoredRunEntry& e = stored.entry();
  const v1::RunProvenance& p = e.provenance();
  std::vector<std::vector<std::string>> rows = {
      {"run", absl::StrCat(e.run_id(), " (server run ", e.server_run_id(), ")")},
      {"started", e.start_time()},
      {"ended", e.end_time()},
      {"preset", e.preset().empty() ? "(inline)" : e.preset()},
      {"controller", e.controller()},
      {"label", e.label()},
      {"end", EndReasonName(e.reason())},
  };
  if (!e.group().empty()) rows.push_back({"group", e.group()});
  std::vector<std::string> tags;
  for (const auto& [key, value] : std::map<std::string, std::string>(e.tags().begin(),
                                                                      e.tags().end())) {
    tags.push_back(absl::StrCat(key, "=", value));
  }
  if (!tags.empty()) rows.push_back({"tags", absl::StrJoin(tags, " ")});
  rows.push_back({"armbench", absl::StrCat(p.version(), " (", p.git_commit(), ", ", p.build_type(),
                                           ", ", p.compiler(), ")")});
  rows.push_back({"libraries", absl::StrCat("Bullet ", p.bullet_version(), ", gRPC ",
                                            p.grpc_version(), ", protobuf ", p.protobuf_version(),
                                            ", Eigen ", p.eigen_version())});
  rows.push_back({"host", absl::StrCat(p.host(), " (", p.cpu(), ")")});
  if (!p.command_line().empty()) rows.push_back({"command", p.command_line()});
  rows.push_back({"request hash", p.request_hash()});
  rows.push_back({"samples", stored.chunks().empty() ? "not stored"
                                                     : absl::StrCat(stored.chunks_size(), " chunks")});
  return FormatTable(rows);
}

absl::Status WriteOutputs(const v1::GetRunResponse& stored, const std::string& out_dir) {
  RunRecord record = RecordOf(stored);
  if (!stored.chunks().empty()) {
    TrajectoryCsv csv;
    const std::string path = (std::filesystem::path(out_dir) / "trajectory.csv").string();
    if (absl::Status s = csv.Open(path, stored.header()); !s.ok()) return s;
    for (const v1::SampleChunk& chunk : stored.chunks()) {
      if (chunk.divergence_tail()) continue;  // the regular samples only
      if (absl::Status s = csv.Append(chunk); !s.ok()) return s;
    }
    if (absl::Status s = csv.Close(); !s.ok()) return s;
    record.csv_path = path;
    record.rows = csv.rows();
  }
  return WriteRunSummary((std::filesystem::path(out_dir) / "summary.json").string(), record,
                         0.0);
}

class ShowRunCommand final : public Command {
 public:
  explicit ShowRunCommand(CLI::App* app) : Command(app) {
    app->add_option("run_id", run_id_, "a stored run's id (armbench history lists them)")
        ->required();
    app->add_option("--out", out_dir_,
                    "write DIR/summary.json and, when the samples were stored, "
                    "DIR/trajectory.csv");
  }

  absl::StatusOr<Ending> Run(Connection& connection) override {
    auto stored = GetStoredRun(connection, run_id_);
    if (!stored.ok()) return stored.status();
    std::printf("%s\n%s", Description(*stored).c_str(),
                FormatMetricsTable({RecordOf(*stored)}).c_str());
    if (out_dir_.empty()) return Ending::kSuccess;
    if (absl::Status s = WriteOutputs(*stored, out_dir_); !s.ok()) return s;
    std::printf("wrote %s/summary.json%s\n", out_dir_.c_str(),
                stored->chunks().empty() ? "" : " and trajectory.csv");
    return Ending::kSuccess;
  }

 private:
  std::string run_id_;
  std::string out_dir_;
};

}  // namespace

std::unique_ptr<Command> AddShowRunCommand(CLI::App& app) {
  return std::make_unique<ShowRunCommand>(
      app.add_subcommand("show", "print a stored run: provenance, tags, end, metrics"));
}

}  // namespace armbench::client
