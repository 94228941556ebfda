#include "client/stream_ending.h"

#include <cstdint>
#include <cstdio>

#include "absl/strings/str_cat.h"
#include "client/decimation_warning.h"
#include "client/figures/run_figures.h"
#include "client/interrupt.h"
#include "client/manifest.h"
#include "client/summary.h"

namespace armbench::client {
namespace {

// Ctrl-C before any run's header came: nothing ran and nothing is recorded.
absl::StatusOr<Ending> InterruptedBeforeAnyRun(const std::string& out_dir, const char* command) {
  if (auto status = WriteManifest(out_dir, command, {}); !status.ok()) return status;
  std::fprintf(stderr,
               "armbench: interrupted before the run started: nothing was recorded in %s (exit "
               "status %d)\n",
               out_dir.c_str(), ExitCodeOf(Ending::kInterrupted));
  return Ending::kInterrupted;
}

}  // namespace

absl::StatusOr<Ending> FinishStream(const StreamOutcome& outcome, const OutputOptions& output,
                                    const std::string& scenario_file, PresetCatalog& presets,
                                    const char* command, std::vector<std::string> written,
                                    const std::function<Ending()>& ending) {
  WarnIfDecimationHidesVariation(outcome.runs);
  if (output.plots && outcome.end == StreamEnd::kComplete && !Interrupted()) {
    const auto figures = DrawRunFigures({output.out_dir, output.formats, scenario_file,
                                         output.figure_size, output.window},
                                        presets.OfRun(outcome.runs.front()), outcome.runs);
    written.insert(written.end(), figures.begin(), figures.end());
  }
  if (auto status = WriteManifest(output.out_dir, command, written); !status.ok()) return status;
  if (Interrupted()) return InterruptedAfterTheRunStarted(output.out_dir);
  if (!outcome.error.ok()) return StreamFailure(outcome, output.out_dir);
  return ending();
}

Ending InterruptedAfterTheRunStarted(const std::string& out_dir) {
  std::fprintf(stderr,
               "armbench: interrupted: what was recorded is in %s (summary marked cancelled, "
               "no figures) (exit status %d)\n",
               out_dir.c_str(), ExitCodeOf(Ending::kInterrupted));
  return Ending::kInterrupted;
}

absl::StatusOr<Ending> NoRunArrived(const StreamOutcome& outcome, const std::string& out_dir,
                                    const char* command) {
  if (outcome.end == StreamEnd::kInterrupted) return InterruptedBeforeAnyRun(out_dir, command);
  if (outcome.end != StreamEnd::kRejected) return outcome.error;
  const std::string path = out_dir + "/summary.json";
  if (auto status = WriteStreamFailureSummary(path, outcome.end,
                                              std::string(outcome.error.message()));
      !status.ok()) {
    return status;
  }
  if (auto status = WriteManifest(out_dir, command, {path}); !status.ok()) return status;
  return Annotated(outcome.error, absl::StrCat("; no run was recorded (", path,
                                               " says the stream was rejected)"));
}

absl::Status StreamFailure(const StreamOutcome& outcome, const std::string& out_dir) {
  std::int64_t rows = 0;
  bool servers_summaries = true;
  for (const RunRecord& run : outcome.runs) {
    rows += run.rows;
    servers_summaries = servers_summaries && run.stream_end == StreamEnd::kComplete;
  }
  return Annotated(outcome.error,
                   servers_summaries
                       ? absl::StrCat("; what arrived is in ", out_dir, " (", rows,
                                      " samples and the server's summary)")
                       : absl::StrCat("; what arrived is in ", out_dir, " (", rows,
                                      " samples; summary.json says the stream was ",
                                      StreamEndName(outcome.end), ")"));
}

}  // namespace armbench::client
