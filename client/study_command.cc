#include "client/study_command.h"

#include "client/interrupt.h"

#include <signal.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <thread>

#include "absl/strings/str_cat.h"
#include "client/exit_code.h"
#include "absl/strings/str_join.h"
#include "client/point_request.h"
#include "client/progress.h"
#include "client/study_output.h"
#include "client/study_runner.h"
#include "client/study_spec.h"
#include "config/scenario_file.h"

namespace armbench::client {

using config::MessageToJson;
using config::MessageToYaml;
namespace {

// Calls in flight: two per worker. A worker is idle while its next point is resolved, built
// (the pre-run checks) and answered, unless another point already waits in the server's queue;
// with one call per worker, 2 workers gave 1.5–1.66× one worker's throughput. A remote server's
// worker count is not known here: 4 per replica feeds a 2-core replica (default --workers =
// cores). Points beyond the workers wait in the server's queue (--max-queue, default 16).
int DefaultParallel(const Connection& connection) {
  if (connection.target() == "in-process") {
    return static_cast<int>(2 * std::max(1u, std::thread::hardware_concurrency()));
  }
  const auto replicas = std::count(connection.target().begin(), connection.target().end(), ',') + 1;
  return static_cast<int>(4 * replicas);
}

}  // namespace

absl::StatusOr<StudyOutcome> RunStudy(Connection& connection, v1::StudySpec spec,
                                      const StudyOptions& options) {
  auto points = ExpandPoints(spec);
  if (!points.ok()) return points.status();
  StudyOutcome outcome;
  auto runs = StudyRuns(spec, *points, PointRequestWithSets());
  if (!runs.ok()) return runs.status();
  outcome.runs = *std::move(runs);

  if (options.plan_only) {
    std::error_code ec;
    std::filesystem::create_directories(options.out_dir, ec);
    const std::string path = (std::filesystem::path(options.out_dir) / "plan.jsonl").string();
    std::ofstream plan(path, std::ios::binary | std::ios::trunc);
    for (const v1::SweepRun& run : outcome.runs) {
      auto json = MessageToJson(run, /*pretty=*/false);
      if (!json.ok()) return json.status();
      plan << *json << '\n';
    }
    if (!plan) return absl::PermissionDeniedError(absl::StrCat(path, ": cannot write"));
    std::printf("study %s: %zu runs planned in %s\n", spec.name().c_str(), outcome.runs.size(),
                path.c_str());
    return outcome;
  }
  auto results = StudyResults::Open(options.out_dir);
  if (!results.ok()) return results.status();
  StudyResults& done = **results;
  std::vector<v1::SweepRun> todo;
  for (const v1::SweepRun& run : outcome.runs) {
    if (done.Find(run.key()) == nullptr) todo.push_back(run);
  }
  outcome.reused = outcome.runs.size() - todo.size();
  // The spec as run, for the record.
  if (auto json = MessageToJson(spec); json.ok()) {
    std::ofstream(std::filesystem::path(options.out_dir) / "study.json", std::ios::trunc) << *json;
  }
  std::printf("study %s: %zu points × %zu variants = %zu runs; %zu done in %s, %zu to run\n",
              spec.name().c_str(), points->size(), StudyVariants(spec).size(),
              outcome.runs.size(), outcome.reused, options.out_dir.c_str(), todo.size());
  if (done.skipped_lines() > 0) {
    std::printf("note: %d unreadable lines of %s skipped (their runs are run again)\n",
                done.skipped_lines(), done.path().c_str());
  }
  std::fflush(stdout);

  std::optional<InterruptPoll> poll;
  if (options.interrupted == nullptr) poll.emplace();
  SweepOptions sweep;
  sweep.concurrency = options.parallel > 0 ? options.parallel : DefaultParallel(connection);
  sweep.runs_per_call = options.runs_per_call;
  sweep.interrupted = options.interrupted != nullptr ? options.interrupted : poll->flag();
  SweepStats stats;
  sweep.stats = &stats;
  Progress progress(options.progress && Progress::StderrIsTerminal(), "study",
                    static_cast<double>(todo.size()));
  std::size_t finished = 0;
  const absl::Status status =
      todo.empty() ? absl::OkStatus()
                   : RunSweep(connection.stub(), todo, sweep, [&](const v1::SweepResponse& r) {
                       progress.Update(static_cast<double>(++finished));
                       return done.Append(r);
                     });
  progress.Finish();
  outcome.retries = stats.retries.load();
  outcome.interrupted = absl::IsCancelled(status) && sweep.interrupted->load();
  outcome.results = OrderedResults(outcome.runs, done);

  // The outputs hold whatever finished, also after an interrupt or an error.
  const std::string dir = options.out_dir;
  if (auto s = WriteStudyCsv(dir + "/results.csv", spec, outcome.results); !s.ok()) return s;
  if (auto s = WriteStudySummary(dir + "/summary.json", spec, outcome.runs, outcome.results);
      !s.ok()) {
    return s;
  }
  if (!status.ok() && !outcome.interrupted) {
    return Annotated(status, absl::StrCat(" (", outcome.results.size(), " of ",
                                          outcome.runs.size(), " runs are done in ", dir,
                                          "; rerun to resume)"));
  }
  if (options.plots && !outcome.interrupted) {
    auto figures = WriteStudyFigures(dir, spec, outcome.results, options.plot_metrics,
                                     options.formats);
    if (absl::IsNotFound(figures.status())) {
      std::fprintf(stderr, "armbench: note: gnuplot not found; figures skipped\n");
    } else if (!figures.ok()) {
      std::fprintf(stderr, "armbench: note: %s; figures skipped\n",
                   std::string(figures.status().message()).c_str());
    } else if (!figures->empty()) {
      std::printf("figures: %zu in %s (plot.gp redraws them)\n", figures->size(), dir.c_str());
    }
  }
  return outcome;
}

absl::StatusOr<int> StudyCommand(Connection& connection, const std::string& spec_path,
                                 const std::vector<std::string>& sets,
                                 const StudyOptions& options) {
  auto spec = LoadStudySpec(spec_path, sets);
  if (!spec.ok()) return spec.status();
  auto outcome = RunStudy(connection, *std::move(spec), options);
  if (!outcome.ok()) return outcome.status();
  if (options.plan_only) return 0;
  int completed = 0, diverged = 0;
  for (const v1::SweepResponse& r : outcome->results) {
    completed += r.summary().reason() == v1::END_REASON_COMPLETED ? 1 : 0;
    diverged += r.summary().reason() == v1::END_REASON_DIVERGED ? 1 : 0;
  }
  std::printf("%s: %zu of %zu runs done (%d completed, %d diverged); wrote %s/{results.jsonl,"
              "results.csv,summary.json}\n",
              outcome->interrupted ? "interrupted" : "done", outcome->results.size(),
              outcome->runs.size(), completed, diverged, options.out_dir.c_str());
  if (outcome->interrupted) {
    std::printf("rerun the same command to run the remaining %zu\n",
                outcome->runs.size() - outcome->results.size());
    return kExitInterrupted;
  }
  return 0;
}

}  // namespace armbench::client
