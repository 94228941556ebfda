#pragma once
// `armbench bench SUITE.yaml`: runs a suite's cases (client/suite.h) and checks their
// expectations; a text report on stdout, JUnit XML with --junit, DIR/summary.json and the
// failing cases' trajectories with --out, regressions against an earlier --out with --baseline.
// Ends kSuccess when every check passes, kClaimFailed when one fails, kInterrupted on Ctrl-C; a
// case that could not run makes the command fail with that case's error.

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "client/command.h"

namespace armbench::client {

struct BenchOptions {
  std::string suite_path;     ///< the suite file; not empty
  std::string junit_path;     ///< empty: no JUnit XML
  bool progress{true};
  std::string case_name;      ///< --case: only this case; empty: every case
  std::string out_dir;        ///< --out: DIR/summary.json, failing cases' trajectories
  std::string baseline_path;  ///< --baseline OLD/summary.json (of an earlier --out)
  double tolerance{0.05};     ///< --tolerance, as a fraction, >= 0

  /// OK, or INVALID_ARGUMENT naming the first option out of its bounds ("suite: must not be
  /// empty", "--tolerance: must be >= 0, got -0.1").
  absl::Status Validate() const;
};

std::unique_ptr<Command> AddBenchCommand(CLI::App& app);

}  // namespace armbench::client
