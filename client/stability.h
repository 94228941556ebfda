#pragma once
// `armbench stability`: the step-size study's request and its table (its figure:
// client/figures/stability_figures.h).

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

/// The study's own settings (the scenario and controllers come as for compare).
struct StabilitySettings {
  double dt_low{0}, dt_high{0};          ///< 0: the server's default
  double period_low{0}, period_high{0};  ///< 0: the server's default
  bool skip_control_period{false};
  std::string metric;                    ///< empty: the server's (max_abs_e_tail)
  /// "10%" (of the reference run's metric) or "0.001" (in the metric's unit), as ReadTolerance
  /// (client/suite.h) reads a suite's; empty: the server's (10%).
  std::string tolerance;
  double resolution{0};                  ///< 0: the server's

  /// OK, or INVALID_ARGUMENT naming the flag of the first value that is negative or not finite
  /// ("--dt-low: must be >= 0, got -1"), or a tolerance that is no number or percentage > 0.
  absl::Status Validate() const;
};

/// The Stability request of a Compare request's scenario and runs with `settings` (valid: its
/// Validate() is OK).
v1::StabilityRequest ToStabilityRequest(const v1::CompareRequest& compare,
                                        const StabilitySettings& settings);

/// Per controller and study: the largest passing and smallest failing value, the reference
/// metric, and every run (value, end, metric, pass).
std::string FormatStabilityTable(const v1::StabilityResponse& response);

}  // namespace armbench::client
