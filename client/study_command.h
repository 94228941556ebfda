#pragma once
// `armbench study SPEC.yaml --out DIR`: expands a study, runs what DIR does not hold yet over the
// connection (several replicas: round_robin), appends each result as it arrives, then writes
// results.csv, summary.json and figures (client/study_output.h, client/figures/study_figures.h).
// Ctrl-C stops it; what finished is kept, and the same command resumes.

#include <CLI/CLI.hpp>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "client/command.h"
#include "client/connection.h"

namespace armbench::client {

struct StudyOptions {
  std::string out_dir;
  int parallel{0};                ///< Sweep calls in flight, >= 0; 0: 2 per replica of --server
  int runs_per_call{1};           ///< >= 1
  bool plots{true};
  bool progress{true};
  std::vector<std::string> plot_metrics;  ///< empty: every metric
  std::vector<std::string> formats{"png"};  ///< --formats: the figures' formats
  const std::atomic<bool>* interrupted{nullptr};  ///< null: the command installs a SIGINT flag
  /// Only write DIR/plan.jsonl (every run as a SweepRun, protobuf JSON, in point order) and
  /// run nothing: for clients that execute the runs themselves (client/python/armbench_study.py)
  /// and append to DIR/results.jsonl; a later `armbench study` into DIR finds them done.
  bool plan_only{false};

  /// OK, or INVALID_ARGUMENT naming the flag of the first option out of its bounds ("--out:
  /// must not be empty", "--runs-per-call: must be >= 1, got 0", "--formats: ...").
  absl::Status Validate() const;
};

/// What a study left in its directory.
struct StudyOutcome {
  std::vector<v1::SweepRun> runs;           ///< every run, in point order
  std::vector<v1::SweepResponse> results;   ///< the finished ones, in the same order
  std::size_t reused{0};                    ///< found done in the directory
  bool interrupted{false};
  int retries{0};                           ///< calls retried (a replica failed or was busy)
};

/// Runs a study into options.out_dir (resuming) and writes its outputs; the engine behind the
/// study command and the suites' study cases.
absl::StatusOr<StudyOutcome> RunStudy(Connection& connection, v1::StudySpec spec,
                                      const StudyOptions& options);

/// The study command: ends kSuccess when done, kInterrupted when Ctrl-C stopped it.
std::unique_ptr<Command> AddStudyCommand(CLI::App& app);

}  // namespace armbench::client
