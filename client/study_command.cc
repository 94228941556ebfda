#include "client/study_command.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <thread>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "base/check.h"
#include "client/exit_code.h"
#include "client/figures/plots.h"
#include "client/figures/study_figures.h"
#include "client/interrupt.h"
#include "client/point_request.h"
#include "client/progress.h"
#include "client/study_output.h"
#include "client/study_runner.h"
#include "client/study_spec.h"
#include "config/scenario_file.h"

namespace armbench::client {

using config::MessageToJson;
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

// --plan: DIR/plan.jsonl, every run as a SweepRun in point order; nothing runs.
absl::Status WritePlan(const v1::StudySpec& spec, const StudyOutcome& outcome,
                       const std::string& out_dir) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  const std::string path = (std::filesystem::path(out_dir) / "plan.jsonl").string();
  std::ofstream plan(path, std::ios::binary | std::ios::trunc);
  for (const v1::SweepRun& run : outcome.runs) {
    auto json = MessageToJson(run, /*pretty=*/false);
    if (!json.ok()) return json.status();
    plan << *json << '\n';
  }
  if (!plan) return absl::PermissionDeniedError(absl::StrCat(path, ": cannot write"));
  std::printf("study %s: %zu runs planned in %s\n", spec.name().c_str(), outcome.runs.size(),
              path.c_str());
  return absl::OkStatus();
}

// Says what the study holds and what is left to run.
void ReportPlan(const v1::StudySpec& spec, std::size_t points, const StudyOutcome& outcome,
                std::size_t todo, const StudyResults& done, const std::string& out_dir) {
  std::printf("study %s: %zu points × %zu variants = %zu runs; %zu done in %s, %zu to run\n",
              spec.name().c_str(), points, StudyVariants(spec).size(), outcome.runs.size(),
              outcome.reused, out_dir.c_str(), todo);
  if (done.skipped_lines() > 0) {
    std::printf("note: %d unreadable lines of %s skipped (their runs are run again)\n",
                done.skipped_lines(), done.path().c_str());
  }
  std::fflush(stdout);
}

// Runs `todo`, each result appended to `done` as it arrives; the sweep's status (CANCELLED when
// interrupted). Sets outcome.retries and outcome.interrupted.
absl::Status RunPending(Connection& connection, const std::vector<v1::SweepRun>& todo,
                        const StudyOptions& options, StudyResults& done, StudyOutcome& outcome) {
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
  return status;
}

// The study's figures; none is no failure (said on stderr).
void DrawFigures(const v1::StudySpec& spec, const StudyOutcome& outcome,
                 const StudyOptions& options) {
  auto figures = WriteStudyFigures(options.out_dir, spec, outcome.results, options.plot_metrics,
                                   options.formats);
  if (absl::IsNotFound(figures.status())) {
    std::fprintf(stderr, "armbench: note: gnuplot not found; figures skipped\n");
  } else if (!figures.ok()) {
    std::fprintf(stderr, "armbench: note: %s; figures skipped\n",
                 std::string(figures.status().message()).c_str());
  } else if (!figures->empty()) {
    std::printf("figures: %zu in %s (plot.gp redraws them)\n", figures->size(),
                options.out_dir.c_str());
  }
}

}  // namespace

absl::Status StudyOptions::Validate() const {
  const base::FieldPath root;
  if (out_dir.empty()) return base::Check::Invalid(root.Field("--out"), "must not be empty");
  if (absl::Status s = base::Check::AtLeast(root.Field("--parallel"), parallel, 0); !s.ok()) {
    return s;
  }
  if (absl::Status s = base::Check::AtLeast(root.Field("--runs-per-call"), runs_per_call, 1);
      !s.ok()) {
    return s;
  }
  return ParseFigureFormats(absl::StrJoin(formats, ","), "--formats").status();
}

absl::StatusOr<StudyOutcome> RunStudy(Connection& connection, v1::StudySpec spec,
                                      const StudyOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  auto points = ExpandPoints(spec);
  if (!points.ok()) return points.status();
  StudyOutcome outcome;
  auto runs = StudyRuns(spec, *points, PointRequestWithSets());
  if (!runs.ok()) return runs.status();
  outcome.runs = *std::move(runs);
  if (options.plan_only) {
    if (absl::Status s = WritePlan(spec, outcome, options.out_dir); !s.ok()) return s;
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
  ReportPlan(spec, points->size(), outcome, todo.size(), done, options.out_dir);
  const absl::Status status = RunPending(connection, todo, options, done, outcome);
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
  if (options.plots && !outcome.interrupted) DrawFigures(spec, outcome, options);
  return outcome;
}

namespace {

class StudyCommand final : public Command {
 public:
  explicit StudyCommand(CLI::App* app) : Command(app) {
    app->add_option("spec", spec_path_, "study file (YAML; see studies/)")
        ->required()
        ->check(CLI::ExistingFile);
    app->add_option("--out", options_.out_dir,
                    "output directory (rerunning into it skips the runs it holds)")
        ->required();
    app->add_option("--set", sets_,
                    "override a field of the study file, PATH=VALUE (base.options.duration=1, "
                    "monte_carlo.samples=10, axes.0.values=[1,2]); repeatable")
        ->allow_extra_args(false);
    app->add_option("--parallel", options_.parallel,
                    "Sweep calls in flight (default: 4 per replica of --server, or 2 per core "
                    "in-process: a worker's next point waits queued while its last one ends)")
        ->check(CLI::PositiveNumber);
    app->add_option("--runs-per-call", options_.runs_per_call, "runs per Sweep call")
        ->check(CLI::PositiveNumber);
    app->add_option("--plot-metrics", plot_metrics_,
                    "metrics to draw, comma separated (default: every metric)");
    app->add_option("--formats", formats_, "figure formats, comma separated: png, svg")
        ->capture_default_str();
    app->add_flag("--plan", options_.plan_only,
                  "only write DIR/plan.jsonl (the runs, for a client that executes them itself)");
    app->add_flag("--no-plots", no_plots_, "do not draw figures");
    app->add_flag("--no-progress", no_progress_, "no progress bar");
  }

  absl::Status CheckUsage() override {
    options_.plots = !no_plots_;
    options_.progress = !no_progress_;
    for (absl::string_view m : absl::StrSplit(plot_metrics_, ',', absl::SkipEmpty())) {
      options_.plot_metrics.emplace_back(m);
    }
    auto formats = ParseFigureFormats(formats_, "--formats");
    if (!formats.ok()) return formats.status();
    options_.formats = *std::move(formats);
    return absl::OkStatus();
  }

  absl::StatusOr<Ending> Run(Connection& connection) override {
    auto spec = LoadStudySpec(spec_path_, sets_);
    if (!spec.ok()) return spec.status();
    auto outcome = RunStudy(connection, *std::move(spec), options_);
    if (!outcome.ok()) return outcome.status();
    if (options_.plan_only) return Ending::kSuccess;
    int completed = 0, diverged = 0;
    for (const v1::SweepResponse& r : outcome->results) {
      completed += r.summary().reason() == v1::END_REASON_COMPLETED ? 1 : 0;
      diverged += r.summary().reason() == v1::END_REASON_DIVERGED ? 1 : 0;
    }
    std::printf("%s: %zu of %zu runs done (%d completed, %d diverged); wrote %s/{results.jsonl,"
                "results.csv,summary.json}\n",
                outcome->interrupted ? "interrupted" : "done", outcome->results.size(),
                outcome->runs.size(), completed, diverged, options_.out_dir.c_str());
    if (!outcome->interrupted) return Ending::kSuccess;
    std::printf("rerun the same command to run the remaining %zu\n",
                outcome->runs.size() - outcome->results.size());
    return Ending::kInterrupted;
  }

 private:
  std::string spec_path_;
  std::vector<std::string> sets_;
  StudyOptions options_;
  std::string plot_metrics_;
  std::string formats_{"png"};  // a study draws dozens of figures: PNG unless asked
  bool no_plots_{false};
  bool no_progress_{false};
};

}  // namespace

std::unique_ptr<Command> AddStudyCommand(CLI::App& app) {
  return std::make_unique<StudyCommand>(app.add_subcommand(
      "study", "a grid / Monte Carlo study: results.csv, summary.json, figures; resumable"));
}

}  // namespace armbench::client
