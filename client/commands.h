#pragma once
// The CLI's commands, each returning the process exit code or an error for main() to print as
// one line (client/exit_code.h: the exit statuses and how a failure maps onto them).

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/connection.h"
#include "client/exit_code.h"
#include "client/request.h"
#include "client/stability.h"

namespace armbench::client {

/// Output and display options shared by run and compare.
struct OutputOptions {
  std::string out_dir;
  double sample_rate_hz{0.0};  ///< > 0: CSV sample rate unless options.decimation is set
  bool plots{true};
  std::vector<std::string> formats{"png", "svg"};  ///< --formats: the figures' formats
  bool progress{true};            ///< still only when stderr is a terminal
};

absl::StatusOr<int> ListPresets(Connection& connection);
absl::StatusOr<int> ListControllers(Connection& connection, const std::string& preset);
/// The bundled arms (scene.arm.model): a line each, then their joints and limits.
absl::StatusOr<int> ListModels(Connection& connection);
/// show-preset: by default the preset's resolved request naming the preset; `standalone`: the
/// same values without the preset name, clear_* flags or options.decimation.
struct ShowOptions {
  bool standalone{false};
  double sample_rate_hz{0.0};  ///< > 0: write options.decimation for this rate
};
absl::StatusOr<int> ShowPreset(Connection& connection, const std::string& preset,
                               const std::string& controller, const ShowOptions& options = {});
absl::StatusOr<int> RunCommand(Connection& connection, const RequestSpec& spec,
                               const OutputOptions& output);
absl::StatusOr<int> CompareCommand(Connection& connection, const RequestSpec& spec,
                                   const std::vector<std::string>& controllers,
                                   const OutputOptions& output);
struct BenchOptions {
  std::string suite_path;
  std::string junit_path;     ///< empty: no JUnit XML
  bool progress{true};
  std::string case_name;      ///< --case: only this case; empty: every case
  std::string out_dir;        ///< --out: DIR/summary.json, failing cases' trajectories
  std::string baseline_path;  ///< --baseline OLD/summary.json (of an earlier --out)
  double tolerance{0.05};     ///< --tolerance, as a fraction
};

/// The step-size study of `controllers` on the scenario: table on stdout, figures and data in
/// output.out_dir.
absl::StatusOr<int> StabilityCommand(Connection& connection, const RequestSpec& spec,
                                     const std::vector<std::string>& controllers,
                                     const StabilitySettings& settings,
                                     const OutputOptions& output);
/// Exit 0 when every check passes, kExitClaimFailed when one fails; a case that could not run
/// makes it exit as that failure (ExitCodeFor), Ctrl-C kExitInterrupted.
absl::StatusOr<int> BenchCommand(Connection& connection, const BenchOptions& options);

}  // namespace armbench::client
