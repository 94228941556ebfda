#pragma once
// Benchmark suites (`armbench bench SUITE.yaml`): cases (a preset, controllers, overrides) with
// expectations on their runs' metrics, reported as text and as JUnit XML.
//
//   name: paper
//   cases:
//     - name: arm3
//       preset: paper-arm3
//       controllers: [proposed, proposed_known, song_huang]
//       scenario: {options: {duration: 20}}       # optional: a request tree, as a scenario file
//       set: [options.dt=1e-4]                   # optional: --set overrides
//       expect:
//         - proposed.max_abs_e_tail < 0.005
//         - proposed_known.rms_e_post_fault < song_huang.rms_e_post_fault
//         - "*.diverged == 0"                    # every run of the case
//
// Each side of a comparison is arithmetic (muparser syntax: + - * / ^, parentheses, min, max,
// abs, ...) over numbers and LABEL.METRIC references: a metric of the RunSummary (a name the
// metric table does not know is refused when the suite loads, before anything runs), or one of
// completed, diverged (1 or 0), end_time, steps, samples, wall_time_s. `*` stands for each run of
// the case:  proposed.rms_e < 0.9 * song_huang.rms_e,  "*.diverged == 0".
//
// A case may run a study instead of controllers (`study: FILE` relative to the suite, `set:` then
// edits the study file as `armbench study --set` does); its expectations read the study's
// summary.json per variant, LABEL.STAT with STAT failure_rate, completed, diverged, runs, or
// METRIC_mean / _std / _median / _p5 / _p95 / _min / _max:  "proposed.failure_rate <= 0.02".
//
// `armbench bench SUITE --out DIR` writes DIR/summary.json (every case's runs with their end and
// metrics) and keeps the trajectories of the failing cases' runs under DIR/<case>/; with
// `--baseline OLD/summary.json --tolerance 5%` every lower-is-better metric of every run the
// baseline holds must stay within the tolerance above its baseline value, and a run the baseline
// has completed must complete.

#include <yaml-cpp/yaml.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/runner.h"

namespace armbench::client {

/// One side of a comparison: an expression over numbers and LABEL.METRIC references.
struct Operand {
  std::string text;               ///< as written ("*." stands for each run)
  std::vector<std::string> refs;  ///< the LABEL.METRIC references, "*" for the wildcard label
  bool is_number() const { return refs.empty(); }
};

struct Expectation {
  std::string text;  ///< as written
  Operand lhs, rhs;
  std::string op;    ///< <, <=, >, >=, ==, !=
};

/// Parses "proposed.max_abs_e_tail < 0.9 * song_huang.max_abs_e_tail"; refuses syntax errors
/// and references that are not LABEL.METRIC.
absl::StatusOr<Expectation> ParseExpectation(const std::string& text);

/// The names an operand may read besides the metric table's (completed, diverged, ...).
const std::vector<std::string>& RunFieldNames();
/// The names a study case's operand may read (failure_rate, rms_e_median, ...).
bool IsStudyStatName(const std::string& name);

struct SuiteCase {
  std::string name;
  std::string preset;
  std::string study;               ///< a study file (absolute, or relative to the suite); empty: a comparison
  std::vector<std::string> controllers;
  YAML::Node scenario;             ///< request tree (may be null)
  std::vector<std::string> sets;   ///< PATH=VALUE
  std::vector<Expectation> expect;
};

/// How far a lower-is-better metric may rise above its baseline value b: a fraction of |b|
/// (relative) or an amount in the metric's unit (absolute). A relative tolerance allows no rise
/// over a zero baseline; the check then says to give the metric an absolute one.
struct Tolerance {
  double value{0.05};
  bool relative{true};
  /// b + the allowed rise.
  double Bound(double baseline) const;
};

/// The tolerances of a baseline comparison: per metric (a suite's `tolerance:` map), else the
/// fallback (--tolerance, relative).
struct Tolerances {
  Tolerance fallback;
  std::map<std::string, Tolerance> per_metric;
  const Tolerance& For(const std::string& metric) const;
};

/// A tolerance's text: a number >= 0 (absolute) or a percentage (relative: "5%" is 0.05);
/// nothing when it is neither. One reading for bench's, a suite's and stability's tolerances.
std::optional<Tolerance> ReadTolerance(const std::string& text);

/// A suite's tolerance entry: "2%" (relative) or "0.05" (absolute, the metric's unit), >= 0;
/// INVALID_ARGUMENT naming `what` otherwise.
absl::StatusOr<Tolerance> ParseMetricTolerance(const std::string& text, const std::string& what);

struct Suite {
  std::string name;
  std::vector<SuiteCase> cases;
  /// `tolerance: {rms_e_post_fault: 2%, settling_time: 0.05}`: per metric, against a baseline.
  std::map<std::string, Tolerance> tolerances;
};

/// Loads and checks a suite file; errors name the file, the case and the entry.
absl::StatusOr<Suite> LoadSuite(const std::string& path);

/// One evaluated check (a wildcard expectation gives one per run).
struct CheckResult {
  std::string text;      ///< the check with the wildcard resolved
  bool passed{false};
  std::string measured;  ///< "proposed.max_abs_e_tail = 0.00123"
};

std::vector<CheckResult> Evaluate(const Expectation& expectation,
                                  const std::vector<RunRecord>& runs);

/// A study case's values: per variant label, each statistic by name (IsStudyStatName).
using StudyStats = std::map<std::string, std::map<std::string, double>>;
std::vector<CheckResult> EvaluateStudy(const Expectation& expectation, const StudyStats& stats);

/// Checks the runs against a baseline's: every lower-is-better metric within its tolerance of
/// its baseline value, a run completed in the baseline completed now. One check per run; a
/// failing check lists every metric that regressed.
std::vector<CheckResult> CompareWithBaseline(const std::vector<RunRecord>& runs,
                                             const std::map<std::string, RunRecord>& baseline,
                                             const Tolerances& tolerances);
/// The same with one relative tolerance for every metric.
std::vector<CheckResult> CompareWithBaseline(const std::vector<RunRecord>& runs,
                                             const std::map<std::string, RunRecord>& baseline,
                                             double tolerance);

/// "5%" → 0.05, "0.05" → 0.05; >= 0.
absl::StatusOr<double> ParseTolerance(const std::string& text);

/// The outcome of a case: its checks, or the error that kept it from running.
struct CaseResult {
  std::string name;
  absl::Status error;  ///< not OK: the case did not run, for this reason
  double time_s{0};
  std::vector<CheckResult> checks;
};

/// JUnit XML: a testsuite per case, a testcase per check (a case that did not run: one errored
/// testcase).
std::string JUnitXml(const std::string& suite_name, const std::vector<CaseResult>& cases);

}  // namespace armbench::client
