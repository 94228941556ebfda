#pragma once
// The M4 reduction of a line chart (Jugel et al., "M4: A Visualization-Oriented Time Series
// Data Aggregation", VLDB 2014): per pixel column of the plot area, the first, last, minimum
// and maximum sample of a series draw the same pixels as all of its samples (the lines between
// columns join the same first and last samples, and inside a column the line covers the same
// span from its minimum to its maximum). A figure is drawn from these rows instead of every
// sample: a few thousand points per curve instead of 20,000 and more.

#include <cstddef>
#include <span>
#include <vector>

namespace armbench::sim {

/// The time range a plot area draws and its width in pixel columns: column c holds the t with
/// floor((t - t0) / (t1 - t0) · columns) = c (t = t1 in the last). The caller makes the columns
/// the plot area's pixels (its terminal width times the margins' span, set explicitly).
struct PixelColumns {
  double t0{0};
  double t1{1};
  int columns{1};  ///< ≥ 1
};

/// The column of `t` in `area`: -1 left of it, area.columns right of it.
int ColumnOf(double t, const PixelColumns& area);

/// The rows of the series (t[i], v[i]) (t non-decreasing) to draw it on `area`: for each run of
/// finite values and each column it touches, the first, last, minimum and maximum row (the
/// samples left and right of the area are one column each, so that the lines entering and
/// leaving it are kept); and the first non-finite row of every gap (a gap in the line). Sorted,
/// each row once.
std::vector<std::size_t> M4Rows(std::span<const double> t, std::span<const double> v,
                                const PixelColumns& area);

/// The same for a band between `low` and `high` (low <= high): per column, its first and last row,
/// the row of the lowest `low` and the row of the highest `high`: the band fills the same span
/// of the column, from its lowest to its highest edge. A gap where either edge is not finite.
std::vector<std::size_t> M4BandRows(std::span<const double> t, std::span<const double> low,
                                    std::span<const double> high, const PixelColumns& area);

}  // namespace armbench::sim
