#pragma once
// A study's output directory:
//   results.jsonl   one SweepResponse (protobuf JSON) per finished run, appended and flushed as
//                   each arrives; a rerun of the same study reads it and skips the runs whose key
//                   it holds (resuming; nothing that finished is lost to Ctrl-C or a crash)
//   results.csv     tidy: a row per run in point order (point, variant, coordinates, end
//                   reason, end time, fault time, steps, wall time, every metric, detail)
//   summary.json    per variant: runs, completed, diverged, failure_rate and, per metric over
//                   its completed runs, n, mean, std, min, p5, median, p95, max
//   plot.gp, <metric>/ figures (PNG, gnuplot; client/figures/study_figures.h), a folder per
//                   metric: the metric against each numeric grid axis (the other axes' values as
//                   colours), a heatmap per variant for a 2-D numeric product grid, and ECDFs for
//                   Monte Carlo studies

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

class StudyResults {
 public:
  /// Opens DIR/results.jsonl (created when missing) and reads what earlier runs wrote; a line
  /// that does not parse (cut off by a crash) is skipped and counted.
  static absl::StatusOr<std::unique_ptr<StudyResults>> Open(const std::string& dir);

  const v1::SweepResponse* Find(const std::string& key) const;
  /// Appends one line and flushes it, and records it.
  absl::Status Append(const v1::SweepResponse& response);
  std::size_t size() const { return done_.size(); }
  int skipped_lines() const { return skipped_lines_; }
  const std::string& path() const { return path_; }

 private:
  StudyResults() = default;
  std::string path_;
  std::map<std::string, v1::SweepResponse> done_;
  int skipped_lines_{0};
  std::unique_ptr<std::ofstream> out_;
};

/// The runs' results in run order (runs without one are left out), each with the run's current
/// point and coordinates.
std::vector<v1::SweepResponse> OrderedResults(const std::vector<v1::SweepRun>& runs,
                                              const StudyResults& results);

/// The metric names of the results, in the order the metric table gives.
std::vector<std::string> StudyMetricNames(const std::vector<v1::SweepResponse>& results);

/// Order statistics of a sample: Hyndman–Fan type 7 percentiles (linear between order
/// statistics, numpy's default), the sample standard deviation (n − 1; 0 for n = 1).
struct Aggregate {
  int n{0};
  double mean{0}, std{0}, min{0}, p5{0}, median{0}, p95{0}, max{0};
};
Aggregate Aggregated(std::vector<double> values);
/// The q-quantile (0 ≤ q ≤ 1) of sorted values, type 7.
double Quantile(const std::vector<double>& sorted, double q);

/// A CSV field (RFC 4180): quoted when it holds a comma, quote or newline, quotes doubled.
std::string CsvField(const std::string& text);

absl::Status WriteStudyCsv(const std::string& path, const v1::StudySpec& spec,
                           const std::vector<v1::SweepResponse>& results);

absl::Status WriteStudySummary(const std::string& path, const v1::StudySpec& spec,
                               const std::vector<v1::SweepRun>& runs,
                               const std::vector<v1::SweepResponse>& results);

}  // namespace armbench::client
