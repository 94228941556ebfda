#pragma once
// The step-size study: the largest physics step dt (or, at a fixed dt, the largest control
// period) at which a scenario's run completes and its tail error stays within a tolerance of
// the run at the bracket's smallest value (relative to it by default, or absolute in the
// metric's unit). Bisects geometrically within the bracket.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "scenarios/scenario.h"
#include "sim/simulation.h"

namespace armbench::sim {

enum class StabilityVariable {
  kDt,             ///< the physics step (the control period follows it: control_period = 0)
  kControlPeriod,  ///< the control period at the scenario's dt (a multiple of it)
};

struct StabilityBracket {
  StabilityVariable variable{StabilityVariable::kDt};
  double low{1e-5};    ///< the reference value (the smallest-dt / shortest-period run) [s], > 0
  double high{1e-3};   ///< the bracket's top [s], > low
  /// |metric − reference| allowed, > 0: a fraction of |reference| (relative_tolerance, 0.1: within
  /// 10% of the run at `low`) or an amount in the metric's unit. Relative by default: an absolute
  /// bound means little across plants and metrics whose scales differ by decades.
  double tolerance{0.1};
  bool relative_tolerance{true};
  double resolution{0.1};   ///< stop when high/low ≤ 1 + resolution, > 0
  std::string metric{"max_abs_e_tail"};  ///< a RunSummary metric name
  int max_runs{24};         ///< bound on the runs of one study (the reference included)
};

/// One run of the study.
struct StabilityPoint {
  double value{0};  ///< dt or control period [s]
  EndReason reason{EndReason::kCompleted};
  std::optional<double> metric;
  bool passes{false};
  DivergenceCause cause{DivergenceCause::kNone};
  double end_time{0};
  std::string detail;
};

struct StabilityOutcome {
  std::vector<StabilityPoint> points;  ///< every run, in increasing value
  std::optional<double> reference_metric;  ///< the metric of the run at `low`
  std::string metric_unit;  ///< the metric's unit for the scenario's plant (sim/metrics.h); "" none
  /// The largest passing value and the smallest failing one above it (absent: every run
  /// passed up to `high`, or the reference itself failed).
  std::optional<double> largest_passing, smallest_failing;
  std::string note;  ///< one line: what was found
};

/// Checks a bracket against the scenario; errors name `prefix` + the field ("dt.low: must be
/// > 0, got 0"). Values need not fit a grid: dt is snapped to duration/N, control periods to
/// multiples of dt.
absl::Status ValidateBracket(const StabilityBracket& bracket, const scenarios::Scenario& scenario,
                             std::string_view prefix);

/// Runs the study. `cancelled` (may be empty) is polled by every run; a cancelled study returns
/// what it has with a note saying so.
StabilityOutcome RunStabilityStudy(const scenarios::Scenario& scenario,
                                   const StabilityBracket& bracket,
                                   const std::function<bool()>& cancelled = {});

/// The largest |metric − reference| a run may have and pass: the tolerance, or the tolerance
/// times |reference| when it is relative.
double AllowedDeviation(const StabilityBracket& bracket, double reference);

/// The tolerance as the study's notes say it: "10% of" or "0.001 of".
std::string ToleranceText(const StabilityBracket& bracket);

/// The metric `name` of a run's result (Metrics::Named or the controllability metrics).
std::optional<double> MetricByName(const RunResult& result, std::string_view name);

}  // namespace armbench::sim
