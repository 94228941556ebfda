#pragma once
// The step-size study's figure: the tracking metric against dt and against the control period,
// log axes, drawn by gnuplot.

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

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
