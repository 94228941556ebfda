#pragma once
// A study's figures (gnuplot; PNG unless asked), a folder per metric (DIR/rms_e/…): each metric
// against each numeric grid axis (a log axis for a logspace one; failed runs marked ×), a curve
// per variant in its law's colour and dash (sim/palette.h, as compare draws it) or,
// when the grid has other dimensions, a curve per variant and value of theirs, the other axes'
// values as the colours (a sequential ramp) and the variants as point shapes and dashes, named in
// the legend; a heatmap per variant for a 2-D numeric product grid; ECDFs per metric for Monte
// Carlo studies; for a grid with an axis of names (presets, cases: a fault matrix), a matrix per
// metric and value of the other varying axes (variants × names, each cell coloured by its value,
// a log scale when they span a decade, failed runs grey with a × and their end reason) and the
// same cells as a table beside it (DIR/<metric>/matrix_<metric>.csv and .md). Every title carries
// what the points share: the base's preset and overrides and the axes of one value. DIR/plot.gp
// redraws them from DIR/plots/*.dat.

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

/// The gnuplot script (DIR/plot.gp, its paths relative to DIR) and its data files under
/// DIR/plots/; runs gnuplot. Each figure in each of `formats` ("png", "svg") as
/// DIR/<metric>/<figure>.<format>. Returns the figures written; NotFound when there is no
/// gnuplot. `metrics` empty: every metric.
absl::StatusOr<std::vector<std::string>> WriteStudyFigures(
    const std::string& dir, const v1::StudySpec& spec,
    const std::vector<v1::SweepResponse>& results, const std::vector<std::string>& metrics,
    const std::vector<std::string>& formats = {"png"});

}  // namespace armbench::client
