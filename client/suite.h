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
// An operand is a number or LABEL.METRIC: a metric of the RunSummary, or one of completed,
// diverged (1 or 0), end_time, steps, samples, wall_time_s. `*` stands for each run of the case.

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/runner.h"

namespace armbench::client {

struct Operand {
  bool is_number{false};
  double number{0};
  std::string label;   ///< run label, or "*"
  std::string metric;
};

struct Expectation {
  std::string text;  ///< as written
  Operand lhs, rhs;
  std::string op;    ///< <, <=, >, >=, ==, !=
};

/// Parses "proposed.max_abs_e_tail < 0.005".
absl::StatusOr<Expectation> ParseExpectation(const std::string& text);

struct SuiteCase {
  std::string name;
  std::string preset;
  std::vector<std::string> controllers;
  YAML::Node scenario;             ///< request tree (may be null)
  std::vector<std::string> sets;   ///< PATH=VALUE
  std::vector<Expectation> expect;
};

struct Suite {
  std::string name;
  std::vector<SuiteCase> cases;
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

/// The outcome of a case: its checks, or the error that kept it from running.
struct CaseResult {
  std::string name;
  std::string error;  ///< non-empty: the case did not run
  double time_s{0};
  std::vector<CheckResult> checks;
};

/// JUnit XML: a testsuite per case, a testcase per check (a case that did not run: one errored
/// testcase).
std::string JUnitXml(const std::string& suite_name, const std::vector<CaseResult>& cases);

}  // namespace armbench::client
