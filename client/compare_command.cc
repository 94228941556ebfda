#include "client/compare_command.h"

#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_join.h"
#include "client/interrupt.h"
#include "client/output_options.h"
#include "client/preset_catalog.h"
#include "client/request_flags.h"
#include "client/stopwatch.h"
#include "client/stream_ending.h"
#include "client/summary.h"

namespace armbench::client {
namespace {

// The comparison and what was written, on stdout; the files for the manifest.
std::vector<std::string> Report(const v1::CompareRequest& request, const StreamOutcome& outcome,
                                const std::string& out_dir, const std::string& summary_path,
                                double wall_s) {
  const std::string& preset = outcome.runs.front().header.scenario().preset();
  std::vector<std::string> labels;
  for (const v1::ComparedRun& run : request.runs()) labels.push_back(run.label());
  std::printf("compare %s: %s (%.2f s wall)\n\n%s", preset.empty() ? "scenario" : preset.c_str(),
              absl::StrJoin(labels, ", ").c_str(), wall_s,
              FormatMetricsTable(outcome.runs).c_str());
  std::printf("\nwrote %s/{%s}/trajectory.csv, %s\n", out_dir.c_str(),
              absl::StrJoin(labels, ",").c_str(), summary_path.c_str());
  if (!outcome.runs.empty() && !outcome.runs.front().mat_path.empty()) {
    std::printf("wrote %s/{%s}/trajectory.mat\n", out_dir.c_str(),
                absl::StrJoin(labels, ",").c_str());
  }
  std::vector<std::string> written = {summary_path};
  for (const RunRecord& run : outcome.runs) {
    written.push_back(run.csv_path);
    if (!run.mat_path.empty()) written.push_back(run.mat_path);
    if (!run.tail_csv_path.empty()) written.push_back(run.tail_csv_path);
  }
  return written;
}

class CompareCommand final : public Command {
 public:
  explicit CompareCommand(CLI::App* app) : Command(app) {
    flags_.Add(app);
    flags_.AddFormats(app);
    flags_.AddWindow(app);
    flags_.AddExport(app);
    app->add_option("--controllers", controllers_,
                    "controllers, comma separated; NAME:PARAM=VALUE[:...] for a variant "
                    "(labelled by the entry, e.g. proposed:k=50; a repeated entry gets #2)")
        ->required()
        ->delimiter(',');
  }

  absl::Status CheckUsage() override { return flags_.CheckUsage(); }

  absl::StatusOr<Ending> Run(Connection& connection) override {
    const Stopwatch wall;
    const RequestSpec& spec = flags_.spec();
    const OutputOptions& output = flags_.output();
    PresetCatalog presets(connection);
    auto request = CompareRequestOf(spec, controllers_);
    if (!request.ok()) return request.status();
    // From here a Ctrl-C is the call's to answer (it is cancelled as it starts, and the output
    // says nothing was recorded), never a bare exit past a prepared output folder.
    const InterruptPoll interrupt_before_the_call;
    auto stream = PrepareStream(presets, *request, output, "compare");
    if (!stream.ok()) return stream.status();
    auto outcome = RunCompare(connection, *request, *stream);
    if (!outcome.ok()) return outcome.status();
    const std::vector<RunRecord>& runs = outcome->runs;
    if (runs.empty()) return NoRunArrived(*outcome, output.out_dir, "compare");
    const std::string summary_path = output.out_dir + "/summary.json";
    if (auto status = WriteCompareSummary(summary_path, runs.front().header.scenario().preset(),
                                          runs, wall.seconds(), outcome->end,
                                          std::string(outcome->error.message()));
        !status.ok()) {
      return status;
    }
    return FinishStream(*outcome, output, spec.scenario_file, presets, "compare",
                        Report(*request, *outcome, output.out_dir, summary_path, wall.seconds()),
                        [] { return Ending::kSuccess; });
  }

 private:
  RequestFlags flags_;
  std::vector<std::string> controllers_;
};

}  // namespace

std::unique_ptr<Command> AddCompareCommand(CLI::App& app) {
  return std::make_unique<CompareCommand>(
      app.add_subcommand("compare", "several controllers on one scenario, concurrently"));
}

}  // namespace armbench::client
