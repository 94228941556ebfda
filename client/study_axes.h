#pragma once
// A study's results read by its axes and variants: a run's metric and coordinates, the grid axes
// whose value varies, the grid points, the variants' labels (client/study_output.h writes the
// tables from them, client/figures/study_figures.h the figures).

#include <optional>
#include <string>
#include <vector>

#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

/// The run's value of a metric; nullopt when its summary has none.
std::optional<double> RunMetric(const v1::SweepResponse& r, const std::string& name);

/// A run's value of the coordinate `name` as written ("" when it has none).
std::string CoordinateText(const v1::SweepResponse& r, const std::string& name);

/// The same as a number; nullopt when it has none or it is not one.
std::optional<double> CoordinateValue(const v1::SweepResponse& r, const std::string& name);

/// The axis's name: its own, else its first path.
std::string AxisName(const v1::StudyAxis& axis);

/// The names of the grid axes whose value varies among the results.
std::vector<std::string> VaryingAxes(const v1::StudySpec& spec,
                                     const std::vector<v1::SweepResponse>& results);

/// A run's grid point: its values of the varying axes ("polarity=negative, k=2"; "" for none).
std::string GridPoint(const v1::SweepResponse& r, const std::vector<std::string>& varying);

/// The grid points of the results, in the order they first show them.
std::vector<std::string> GridPoints(const std::vector<v1::SweepResponse>& results,
                                    const std::vector<std::string>& varying);

/// Whether the study samples (Monte Carlo, more than one sample per grid point).
bool IsMonteCarlo(const v1::StudySpec& spec);

/// The labels of the study's variants, in order.
std::vector<std::string> VariantLabels(const v1::StudySpec& spec);

}  // namespace armbench::client
