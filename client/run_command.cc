#include "client/run_command.h"

#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/interrupt.h"
#include "client/output_options.h"
#include "client/preset_catalog.h"
#include "client/request_flags.h"
#include "client/stopwatch.h"
#include "client/stream_ending.h"
#include "client/summary.h"

namespace armbench::client {
namespace {

// A diverged run is not a success: its own ending, said on stderr.
Ending EndingOf(const RunRecord& run) {
  if (run.summary.reason() != v1::END_REASON_DIVERGED) return Ending::kSuccess;
  std::fprintf(stderr, "armbench: the run diverged at t = %g s%s (exit status %d)\n",
               run.summary.end_time(),
               run.summary.detail().empty() ? "" : absl::StrCat(": ", run.summary.detail()).c_str(),
               ExitCodeOf(Ending::kRunDiverged));
  return Ending::kRunDiverged;
}

// The run and what was written, on stdout; the files for the manifest.
std::vector<std::string> Report(const RunRecord& run, const std::vector<RunRecord>& runs,
                                const std::string& summary_path) {
  std::printf("%s\n\n%s", DescribeRun(run).c_str(), FormatMetricsTable(runs).c_str());
  std::printf("\nwrote %s (%lld rows), %s\n", run.csv_path.c_str(),
              static_cast<long long>(run.rows), summary_path.c_str());
  std::vector<std::string> written = {summary_path, run.csv_path};
  if (!run.mat_path.empty()) {
    std::printf("wrote %s\n", run.mat_path.c_str());
    written.push_back(run.mat_path);
  }
  if (!run.tail_csv_path.empty()) {
    std::printf("wrote %s (%lld rows: the last steps before the divergence at full rate)\n",
                run.tail_csv_path.c_str(), static_cast<long long>(run.tail_rows));
    written.push_back(run.tail_csv_path);
  }
  return written;
}

class RunCommand final : public Command {
 public:
  explicit RunCommand(CLI::App* app) : Command(app) {
    flags_.Add(app);
    app->add_option("--controller", flags_.spec().controller, "controller (default: the preset's)");
    flags_.AddFormats(app);
    flags_.AddWindow(app);
    flags_.AddExport(app);
  }

  absl::Status CheckUsage() override { return flags_.CheckUsage(); }

  absl::StatusOr<Ending> Run(Connection& connection) override {
    const Stopwatch wall;
    const RequestSpec& spec = flags_.spec();
    const OutputOptions& output = flags_.output();
    PresetCatalog presets(connection);
    auto request = SimulateRequestOf(spec);
    if (!request.ok()) return request.status();
    // From here a Ctrl-C is the call's to answer (it is cancelled as it starts, and the output
    // says nothing was recorded), never a bare exit past a prepared output folder.
    const InterruptPoll interrupt_before_the_call;
    auto stream = PrepareStream(presets, *request, output, "run");
    if (!stream.ok()) return stream.status();
    auto outcome = RunSimulate(connection, *request, *stream);
    if (!outcome.ok()) return outcome.status();
    // Ctrl-C before its header, or a call that failed or was rejected before it.
    if (outcome->runs.empty()) return NoRunArrived(*outcome, output.out_dir, "run");
    const RunRecord& run = outcome->runs.front();
    const std::string summary_path = output.out_dir + "/summary.json";
    if (auto status = WriteRunSummary(summary_path, run, wall.seconds()); !status.ok()) {
      return status;
    }
    return FinishStream(*outcome, output, spec.scenario_file, presets, "run",
                        Report(run, outcome->runs, summary_path), [&run] { return EndingOf(run); });
  }

 private:
  RequestFlags flags_;
};

}  // namespace

std::unique_ptr<Command> AddRunCommand(CLI::App& app) {
  return std::make_unique<RunCommand>(
      app.add_subcommand("run", "one run: trajectory.csv, summary.json, figures"));
}

}  // namespace armbench::client
