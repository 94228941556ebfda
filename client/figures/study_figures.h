#pragma once
// A study's figures (gnuplot; PNG unless asked): each metric against each numeric grid axis per
// variant (failed runs marked ×), a heatmap per variant for a 2-D numeric product grid, and
// ECDFs per metric for Monte Carlo studies. DIR/plot.gp redraws them from DIR/plots/*.dat.

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

/// The gnuplot script (DIR/plot.gp, its paths relative to DIR) and its data files under
/// DIR/plots/; runs gnuplot. Each figure in each of `formats` ("png", "svg"). Returns the
/// figures written; NotFound when there is no gnuplot. `metrics` empty: every metric.
absl::StatusOr<std::vector<std::string>> WriteStudyFigures(
    const std::string& dir, const v1::StudySpec& spec,
    const std::vector<v1::SweepResponse>& results, const std::vector<std::string>& metrics,
    const std::vector<std::string>& formats = {"png"});

}  // namespace armbench::client
