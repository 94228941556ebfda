#pragma once
// The step-size study's figure: the tracking metric against dt and against the control period,
// log axes, drawn by gnuplot in the run figures' formats and palette.

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

/// The gnuplot script drawing stability.<format> (each of `formats`, as plots.h's: png, svg, pdf,
/// tex/stability.tex) `width_in` inches wide from stability_<label>_<study>.dat, every path
/// relative to the script's directory: a panel per study that ran, each law in its colour and
/// dash (sim/palette.h), labels as they are (max_abs_e_tail, not max subscript abs).
std::string StabilityScript(const v1::StabilityResponse& response,
                            const std::vector<std::string>& formats, double width_in = 7.16);

/// Writes the data files and the script (DIR/stability.gp) and runs gnuplot in DIR; returns the
/// figures written. `written` (optional) gets every file written, figures or not, for the
/// directory's manifest (also when gnuplot fails).
absl::StatusOr<std::vector<std::string>> WriteStabilityFigures(
    const v1::StabilityResponse& response, const std::string& out_dir,
    const std::vector<std::string>& formats, double width_in = 7.16,
    std::vector<std::string>* written = nullptr);

}  // namespace armbench::client
