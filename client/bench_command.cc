#include "client/bench_command.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/match.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "base/check.h"
#include "client/bench_summary.h"
#include "client/client_provenance.h"
#include "client/interrupt.h"
#include "client/manifest.h"
#include "client/progress.h"
#include "client/stored_runs.h"
#include "client/request.h"
#include "client/stopwatch.h"
#include "client/study_command.h"
#include "client/study_output.h"
#include "client/study_spec.h"
#include "client/suite.h"
#include "client/summary.h"

namespace armbench::client {
namespace {

// A study case's per-variant statistics (suite.h): failure_rate, completed, diverged, runs and
// METRIC_mean, _std, ... over the completed runs.
StudyStats VariantStats(const StudyOutcome& outcome) {
  StudyStats stats;
  std::map<std::string, std::map<std::string, std::vector<double>>> values;
  for (const v1::SweepRun& run : outcome.runs) stats[run.variant()]["runs"] += 1;
  for (const v1::SweepResponse& r : outcome.results) {
    auto& s = stats[r.variant()];
    s["finished"] += 1;
    if (r.summary().reason() == v1::END_REASON_DIVERGED) s["diverged"] += 1;
    if (r.summary().reason() != v1::END_REASON_COMPLETED) continue;
    s["completed"] += 1;
    for (const auto& [metric, value] : r.summary().metrics())
      values[r.variant()][metric].push_back(value);
  }
  for (auto& [label, s] : stats) {
    s.try_emplace("completed", 0);
    s.try_emplace("diverged", 0);
    s["failure_rate"] = s["finished"] > 0 ? (s["finished"] - s["completed"]) / s["finished"] : NAN;
    for (const auto& [metric, list] : values[label]) {
      const Aggregate a = Aggregated(list);
      s[metric + "_mean"] = a.mean;
      s[metric + "_std"] = a.std;
      s[metric + "_median"] = a.median;
      s[metric + "_p5"] = a.p5;
      s[metric + "_p95"] = a.p95;
      s[metric + "_min"] = a.min;
      s[metric + "_max"] = a.max;
    }
  }
  return stats;
}

// The cases `options.case_name` selects (every case without one); NOT_FOUND naming the cases
// when it selects none.
absl::StatusOr<std::vector<const SuiteCase*>> SelectCases(const Suite& suite,
                                                         const BenchOptions& options) {
  std::vector<const SuiteCase*> selected;
  std::vector<std::string> names;
  for (const SuiteCase& c : suite.cases) {
    names.push_back(c.name);
    if (options.case_name.empty() || c.name == options.case_name) selected.push_back(&c);
  }
  if (selected.empty()) {
    return absl::NotFoundError(absl::StrCat("--case ", options.case_name, ": no such case in ",
                                            options.suite_path, " (cases: ",
                                            absl::StrJoin(names, ", "), ")"));
  }
  return selected;
}

// A suite's cases run one after the other, their checks counted and reported as they come.
class SuiteRun {
 public:
  SuiteRun(Connection& connection, const BenchOptions& options, const Suite& suite,
           BenchRuns baseline)
      : connection_(connection),
        options_(options),
        suite_(suite),
        baseline_(std::move(baseline)),
        summary_(suite.name) {}

  void SetProvenance(const v1::RunProvenance& provenance) { summary_.SetProvenance(provenance); }

  /// Runs one case; false when the suite stops here (Ctrl-C during it).
  bool RunCase(const SuiteCase& c) {
    std::fflush(stdout);
    CaseResult result;
    result.name = c.name;
    const bool go_on = c.study.empty() ? RunComparison(c, result) : RunStudyCase(c, result);
    if (go_on) results_.push_back(std::move(result));
    return go_on;
  }

  /// The verdict line, summary.json and the JUnit XML; how the suite ended.
  absl::StatusOr<Ending> Finish(std::size_t selected) {
    const bool ok = passed_ == checks_ && errors_ == 0;
    const bool interrupted = Interrupted();
    std::printf("\n%s %s: %d of %d checks passed%s%s\n",
                interrupted ? "INTERRUPTED" : (ok ? "PASS" : "FAIL"), suite_.name.c_str(),
                passed_, checks_,
                errors_ ? absl::StrCat(", ", errors_, " cases did not run").c_str() : "",
                interrupted ? absl::StrCat(" in the ", results_.size(), " of ", selected,
                                           " cases judged before Ctrl-C")
                                  .c_str()
                            : "");
    if (absl::Status s = WriteOutputs(); !s.ok()) return s;
    if (interrupted) return Ending::kInterrupted;
    // A case that could not run is no verdict: the suite fails as that case did.
    if (!first_error_.ok()) return first_error_;
    return ok ? Ending::kSuccess : Ending::kClaimFailed;
  }

 private:
  // A study case: its statistics per variant. Always goes on (its runs are its study's).
  bool RunStudyCase(const SuiteCase& c, CaseResult& result) {
    const Stopwatch wall;
    const std::string dir =
        options_.out_dir.empty()
            ? (std::filesystem::temp_directory_path() /
               absl::StrCat("armbench-bench-", ::getpid(), "-", c.name))
                  .string()
            : (std::filesystem::path(options_.out_dir) / c.name).string();
    absl::StatusOr<StudyOutcome> outcome = [&]() -> absl::StatusOr<StudyOutcome> {
      auto spec = LoadStudySpec(c.study, c.sets);
      if (!spec.ok()) return spec.status();
      StudyOptions study;
      study.out_dir = dir;
      study.plots = !options_.out_dir.empty();
      study.progress = options_.progress;
      return RunStudy(connection_, *std::move(spec), study);
    }();
    if (options_.out_dir.empty()) std::filesystem::remove_all(dir);
    result.time_s = wall.seconds();
    std::printf("\n[%s] study %s  (%.1f s)\n", c.name.c_str(), c.study.c_str(), result.time_s);
    if (!outcome.ok() || outcome->interrupted) {
      CouldNotRun(outcome.ok() ? absl::CancelledError("interrupted") : outcome.status(),
                  /*counts_as_failure=*/!outcome.ok(), result);
      return true;
    }
    const StudyStats stats = VariantStats(*outcome);
    for (const Expectation& e : c.expect) Report(EvaluateStudy(e, stats), result);
    return true;
  }

  // The store baseline of a case: per label, the latest stored run of this suite's case that
  // carries --baseline's tags (looked up before the case runs: its own runs are stored too).
  absl::StatusOr<std::map<std::string, RunRecord>> StoreBaseline(const SuiteCase& c) {
    v1::RunFilter filter;
    for (const auto& [key, value] : options_.baseline_tags) (*filter.mutable_tags())[key] = value;
    (*filter.mutable_tags())["suite"] = suite_.name;
    (*filter.mutable_tags())["case"] = c.name;
    auto stored = ListStoredRuns(connection_, filter, 100);
    if (!stored.ok()) return stored.status();
    std::map<std::string, RunRecord> baseline;
    for (const v1::StoredRunEntry& e : *stored) {  // newest first: the first of a label wins
      if (baseline.contains(e.label())) continue;
      RunRecord& record = baseline[e.label()];
      record.label = e.label();
      record.summary.set_reason(e.reason());
      *record.summary.mutable_metrics() = e.metrics();
      record.has_summary = true;
    }
    return baseline;
  }

  // A comparison case: its runs, summary-only; false when Ctrl-C cut them off.
  bool RunComparison(const SuiteCase& c, CaseResult& result) {
    absl::StatusOr<std::map<std::string, RunRecord>> stored_baseline;
    if (!options_.baseline_tags.empty()) stored_baseline = StoreBaseline(c);
    const Stopwatch wall;
    std::optional<v1::CompareRequest> request;
    absl::StatusOr<std::vector<RunRecord>> runs = Compare(c, request);
    result.time_s = wall.seconds();
    std::printf("\n[%s] %s: %s  (%.1f s)\n", c.name.c_str(), c.preset.c_str(),
                absl::StrJoin(c.controllers, ", ").c_str(), result.time_s);
    if (!runs.ok()) {
      CouldNotRun(runs.status(), /*counts_as_failure=*/true, result);
      return true;
    }
    if (Interrupted()) {
      // Ctrl-C: this case's runs were cancelled part way, so its checks are not judged (their
      // metrics cover [0, t_end) only), and no later case starts.
      std::printf("  interrupted: not judged; the suite stops here\n");
      return false;
    }
    summary_.AddCase(c.name, *runs);
    for (const RunRecord& run : *runs) {
      if (run.summary.reason() != v1::END_REASON_COMPLETED) {
        std::printf("  note  %s\n", DescribeRun(run).c_str());
      }
    }
    for (const Expectation& e : c.expect) Report(Evaluate(e, *runs), result);
    const Tolerances tolerances{{options_.tolerance, true}, suite_.tolerances};
    if (baseline_.contains(c.name)) {
      Report(CompareWithBaseline(*runs, baseline_.at(c.name), tolerances), result);
    }
    if (!options_.baseline_tags.empty()) {
      if (!stored_baseline.ok()) {
        CouldNotRun(stored_baseline.status(), /*counts_as_failure=*/true, result);
      } else if (stored_baseline->empty()) {
        std::printf("  note  no stored run of this case carries %s: nothing to compare with\n",
                    BaselineTags().c_str());
      } else {
        Report(CompareWithBaseline(*runs, *stored_baseline, tolerances), result);
      }
    }
    const bool failed = std::any_of(result.checks.begin(), result.checks.end(),
                                    [](const CheckResult& r) { return !r.passed; });
    if (failed && !options_.out_dir.empty() && request) KeepTrajectories(c, *request);
    return true;
  }

  // The case's runs, summary-only; `request` gets the request sent.
  absl::StatusOr<std::vector<RunRecord>> Compare(const SuiteCase& c,
                                                 std::optional<v1::CompareRequest>& request) {
    RequestSpec spec;
    spec.scenario_tree = c.scenario;
    spec.preset = c.preset;
    spec.sets = c.sets;
    auto built =
        CompareRequestOf(spec, c.controllers, absl::StrCat(options_.suite_path, " case ", c.name));
    if (!built.ok()) return built.status();
    built->set_summary_only(true);
    // The suite and case the runs belong to, for a later --baseline store:… to find them.
    (*built->mutable_context()->mutable_tags())["suite"] = suite_.name;
    (*built->mutable_context()->mutable_tags())["case"] = c.name;
    built->mutable_context()->set_group(absl::StrCat("suite:", suite_.name));
    request = *built;
    StreamOptions stream;
    stream.progress = options_.progress && Progress::StderrIsTerminal();
    stream.progress_label = c.name;
    auto outcome = RunCompare(connection_, *built, stream);
    if (!outcome.ok()) return outcome.status();
    if (!outcome->error.ok()) return outcome->error;  // a case cut off or rejected
    return std::move(outcome->runs);
  }

  // The failing case again with its samples, for a look at what went wrong.
  void KeepTrajectories(const SuiteCase& c, v1::CompareRequest request) {
    request.set_summary_only(false);
    StreamOptions stream;
    stream.out_dir = (std::filesystem::path(options_.out_dir) / c.name).string();
    if (!CreateDirectories(stream.out_dir).ok()) return;
    auto kept = RunCompare(connection_, request, stream);
    if (kept.ok() && kept->error.ok()) {
      std::printf("  trajectories of the failing case: %s/\n", stream.out_dir.c_str());
    }
  }

  // A case that did not run (`counts_as_failure`: its error is the suite's, unless an earlier
  // one is; an interrupted study is not).
  void CouldNotRun(const absl::Status& error, bool counts_as_failure, CaseResult& result) {
    result.error = error;
    std::printf("  ERROR %s\n", std::string(error.message()).c_str());
    ++errors_;
    if (counts_as_failure && first_error_.ok()) {
      first_error_ = Annotated(error, absl::StrCat(" (case ", result.name, " could not run)"));
    }
  }

  void Report(std::vector<CheckResult> found, CaseResult& result) {
    for (CheckResult& r : found) {
      ++checks_;
      passed_ += r.passed ? 1 : 0;
      std::printf("  %s  %s   (%s)\n", r.passed ? "PASS" : "FAIL", r.text.c_str(),
                  r.measured.c_str());
      result.checks.push_back(std::move(r));
    }
  }

  std::string BaselineTags() const {
    std::vector<std::string> tags;
    for (const auto& [key, value] : options_.baseline_tags) tags.push_back(key + "=" + value);
    return absl::StrJoin(tags, ",");
  }

  absl::Status WriteOutputs() const {
    if (!options_.out_dir.empty()) {
      auto path = summary_.Write(options_.out_dir);
      if (!path.ok()) return path.status();
      std::printf("summary: %s\n", path->c_str());
    }
    if (options_.junit_path.empty()) return absl::OkStatus();
    const auto dir = std::filesystem::path(options_.junit_path).parent_path();
    std::error_code ec;
    if (!dir.empty()) std::filesystem::create_directories(dir, ec);
    std::ofstream out(options_.junit_path, std::ios::trunc);
    out << JUnitXml(suite_.name, results_);
    if (!out) {
      return absl::PermissionDeniedError(absl::StrCat(options_.junit_path, ": cannot write"));
    }
    std::printf("junit: %s\n", options_.junit_path.c_str());
    return absl::OkStatus();
  }

  Connection& connection_;
  const BenchOptions& options_;
  const Suite& suite_;
  const BenchRuns baseline_;
  BenchSummary summary_;
  std::vector<CaseResult> results_;
  int checks_{0}, passed_{0}, errors_{0};
  absl::Status first_error_;  // of the first case that could not run: the suite's failure
};

class BenchCommand final : public Command {
 public:
  explicit BenchCommand(CLI::App* app) : Command(app) {
    app->add_option("suite", options_.suite_path, "suite file (YAML)")
        ->required()
        ->check(CLI::ExistingFile);
    app->add_option("--junit", options_.junit_path, "write JUnit XML here");
    app->add_option("--case", options_.case_name, "run only this case");
    app->add_option("--out", options_.out_dir,
                    "write DIR/summary.json (a baseline for later runs) and keep the "
                    "trajectories of failing cases under DIR/<case>/");
    app->add_option("--baseline", options_.baseline_path,
                    "the summary.json of an earlier --out, or store:KEY=VALUE[,...] (the latest "
                    "stored run of each case carrying those tags, e.g. store:branch=main): every "
                    "lower-is-better metric must stay within its tolerance (the suite's "
                    "tolerance map, else --tolerance) of it");
    app->add_option("--tolerance", tolerance_, "allowed regression against --baseline (5% or 0.05)")
        ->capture_default_str();
    app->add_flag("--no-progress", no_progress_, "no progress bar");
  }

  absl::Status CheckUsage() override {
    auto tolerance = ParseTolerance(tolerance_);
    if (!tolerance.ok()) return tolerance.status();
    options_.tolerance = *tolerance;
    if (absl::StartsWith(options_.baseline_path, "store:")) {
      google::protobuf::Map<std::string, std::string> tags;
      const std::vector<std::string> texts =
          absl::StrSplit(options_.baseline_path.substr(6), ',', absl::SkipEmpty());
      if (texts.empty()) {
        return absl::InvalidArgumentError(
            "--baseline: store: needs at least one tag, e.g. store:branch=main");
      }
      if (absl::Status s = ParseTags(texts, "--baseline", &tags); !s.ok()) return s;
      options_.baseline_tags = {tags.begin(), tags.end()};
      options_.baseline_path.clear();
    } else if (!options_.baseline_path.empty() &&
               !std::filesystem::is_regular_file(options_.baseline_path)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--baseline: File does not exist: ", options_.baseline_path));
    }
    options_.progress = !no_progress_;
    return absl::OkStatus();
  }

  absl::StatusOr<Ending> Run(Connection& connection) override {
    if (absl::Status s = options_.Validate(); !s.ok()) return s;
    auto suite = LoadSuite(options_.suite_path);
    if (!suite.ok()) return suite.status();
    auto selected = SelectCases(*suite, options_);
    if (!selected.ok()) return selected.status();
    BenchRuns baseline;
    if (!options_.baseline_path.empty()) {
      auto loaded = LoadBenchSummary(options_.baseline_path);
      if (!loaded.ok()) return loaded.status();
      baseline = *std::move(loaded);
    }
    // A Ctrl-C between the cases' calls is noted, not a bare exit: the next call is cancelled as
    // it starts and the suite reports what it judged.
    const InterruptPoll interrupt_between_calls;
    std::printf("bench %s: %zu cases\n", suite->name.c_str(), selected->size());
    SuiteRun run(connection, options_, *suite, std::move(baseline));
    run.SetProvenance(ClientProvenance(connection.run_context().command_line()));
    for (const SuiteCase* c : *selected) {
      if (Interrupted()) break;  // Ctrl-C during the previous case's rerun with samples
      if (!run.RunCase(*c)) break;
    }
    return run.Finish(selected->size());
  }

 private:
  BenchOptions options_;
  std::string tolerance_{"5%"};
  bool no_progress_{false};
};

}  // namespace

absl::Status BenchOptions::Validate() const {
  const base::FieldPath root;
  if (suite_path.empty()) return base::Check::Invalid(root.Field("suite"), "must not be empty");
  return base::Check::NonNegative(root.Field("--tolerance"), tolerance);
}

std::unique_ptr<Command> AddBenchCommand(CLI::App& app) {
  return std::make_unique<BenchCommand>(
      app.add_subcommand("bench", "run a suite of cases and check its expectations"));
}

}  // namespace armbench::client
