#pragma once
// `armbench stability`: the step-size study's request, its table and its figure (the tracking
// metric against dt and against the control period, log axes, drawn by gnuplot).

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
  double tolerance{0}, resolution{0};    ///< 0: the server's
};

/// The Stability request of a Compare request's scenario and runs with `settings`.
v1::StabilityRequest ToStabilityRequest(const v1::CompareRequest& compare,
                                        const StabilitySettings& settings);

/// Per controller and study: the largest passing and smallest failing value, the reference
/// metric, and every run (value, end, metric, pass).
std::string FormatStabilityTable(const v1::StabilityResponse& response);

/// The gnuplot script drawing stability.<format> (each of `formats`: "png", "svg") from
/// stability_<label>_<study>.dat, every path relative to the script's directory.
std::string StabilityScript(const v1::StabilityResponse& response,
                            const std::vector<std::string>& formats);

/// Writes the data files and the script (DIR/stability.gp) and runs gnuplot in DIR; returns the
/// figures written. `written` (optional) gets every file written, figures or not, for the
/// directory's manifest (also when gnuplot fails).
absl::StatusOr<std::vector<std::string>> WriteStabilityFigures(
    const v1::StabilityResponse& response, const std::string& out_dir,
    const std::vector<std::string>& formats, std::vector<std::string>* written = nullptr);

}  // namespace armbench::client
