#pragma once
// `armbench history`'s trend figures: one per metric, a line per series (a run's label), the
// stored runs oldest to newest along x, each tick naming its commit or its start time.

#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace armbench::client {

/// One stored run's value of one metric.
struct HistoryPoint {
  std::string x;       ///< its tick: the commit ("abc1234") or the start time
  std::string series;  ///< its line: the run's label
  double value{0};
};

/// What one metric's figure shows: its points, oldest first.
struct HistoryMetric {
  std::string name;  ///< "rms_e_post_fault"
  std::string unit;  ///< "rad"; empty when dimensionless or unknown
  std::vector<HistoryPoint> points;
};

/// Writes out_dir/history_METRIC.dat per metric and out_dir/history.gp, and draws
/// out_dir/history_METRIC.FORMAT with gnuplot; the figure files written. NotFound when there is
/// no gnuplot (the data files are written all the same).
absl::StatusOr<std::vector<std::string>> WriteHistoryFigures(
    const std::vector<HistoryMetric>& metrics, const std::string& x_label,
    const std::string& out_dir, const std::vector<std::string>& formats);

}  // namespace armbench::client
