#pragma once
// How run and compare end once their stream is over: the figures and the manifest, and when the
// stream did not deliver everything, Ctrl-C (before any run's header: nothing is recorded; after
// it: what arrived is kept, marked cancelled) or a stream that failed (what arrived is kept, and
// the command fails with the stream's error).

#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/exit_code.h"
#include "client/output_options.h"
#include "client/preset_catalog.h"
#include "client/runner.h"

namespace armbench::client {

/// Once a stream's runs and summary.json are written (`written`, for the manifest): the
/// decimation warning, the figures (of a whole stream only, not of what a failed or interrupted
/// one left; `scenario_file` for their title), DIR/manifest.json for `command` ("run",
/// "compare"); then the command's end: Ctrl-C, the stream's failure, else `ending()`.
absl::StatusOr<Ending> FinishStream(const StreamOutcome& outcome, const OutputOptions& output,
                                    const std::string& scenario_file, PresetCatalog& presets,
                                    const char* command, std::vector<std::string> written,
                                    const std::function<Ending()>& ending);

/// After Ctrl-C: the data and a summary marked cancelled are written, no figures; says so on
/// stderr.
Ending InterruptedAfterTheRunStarted(const std::string& out_dir);

/// A stream that delivered no run, once `command` ("run", "compare") knows it: Ctrl-C before any
/// run's header came (the server was still building the runs: a long run's pre-run check takes
/// seconds) leaves DIR with an empty manifest and ends kInterrupted; a rejected stream leaves a
/// summary.json that says so, a call refused before it started (a bad request, a busy server)
/// leaves nothing, and either fails with the stream's error.
absl::StatusOr<Ending> NoRunArrived(const StreamOutcome& outcome, const std::string& out_dir,
                                    const char* command);

/// A stream that did not complete, once what arrived is written: its error (the call's code, or
/// DATA_LOSS "the server sent …"), saying what is kept.
absl::Status StreamFailure(const StreamOutcome& outcome, const std::string& out_dir);

}  // namespace armbench::client
