#pragma once
// How run and compare end when their stream did not deliver everything: Ctrl-C (before any
// run's header: nothing is recorded; after it: what arrived is kept, marked cancelled) and a
// stream that failed (what arrived is kept, and the command fails with the stream's error).

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/exit_code.h"
#include "client/runner.h"

namespace armbench::client {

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
