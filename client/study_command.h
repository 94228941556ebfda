#pragma once
// `armbench study SPEC.yaml --out DIR`: expands a study, runs what DIR does not hold yet over the
// connection (several replicas: round_robin), appends each result as it arrives, then writes
// results.csv, summary.json and figures (client/study_output.h). Ctrl-C stops it; what finished
// is kept, and the same command resumes.

#include <atomic>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "client/connection.h"

namespace armbench::client {

struct StudyOptions {
  std::string out_dir;
  int parallel{0};                ///< Sweep calls in flight; 0: 2 per replica of --server
  int runs_per_call{1};
  bool plots{true};
  bool progress{true};
  std::vector<std::string> plot_metrics;  ///< empty: every metric
  std::vector<std::string> formats{"png"};  ///< --formats: the figures' formats
  const std::atomic<bool>* interrupted{nullptr};  ///< null: the command installs a SIGINT flag
  /// Only write DIR/plan.jsonl (every run as a SweepRun, protobuf JSON, in point order) and
  /// run nothing: for clients that execute the runs themselves (client/python/armbench_study.py)
  /// and append to DIR/results.jsonl; a later `armbench study` into DIR finds them done.
  bool plan_only{false};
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

/// Exit 0 when done, 130 when interrupted. `sets` override the study file's own fields
/// (LoadStudySpec), e.g. a shorter base.options.duration.
absl::StatusOr<int> StudyCommand(Connection& connection, const std::string& spec_path,
                                 const std::vector<std::string>& sets,
                                 const StudyOptions& options);

}  // namespace armbench::client
