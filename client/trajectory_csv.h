#pragma once
// DIR/trajectory.csv from a run's stream: one row per sample, one column per signal component,
// in the RunHeader's signal order (the server's table, then the controller's own signals):
// `t, q1..qm, dq1..dqm, q_ref1..q_refm, e1..em, u1..um, u_a1..u_am, rho1..rhom, u_min1..,
// u_max1.., u_a_min1.., u_a_max1..`, with options.controllability.alpha on
// `controllability_lambda_min, controllability_lambda_max`, and, for the proposed law,
// `s1..sm, zeta, theta_hat, hbar`. A diverged run's tail goes to a second file of the same
// columns (divergence_tail.csv, client/runner.h).

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

/// Column names of the signals: scalar signals by name, per-joint ones by name and 1-based
/// joint index (q1, q2, …, u_a1, …), as RunHeader.signals declares their shapes.
std::vector<std::string> CsvColumns(const v1::RunHeader& header);

class TrajectoryCsv {
 public:
  /// Creates `path` (and its directory) and writes the header.
  absl::Status Open(const std::string& path, const v1::RunHeader& header);
  /// Appends the chunk's samples; checks its columns against the header.
  absl::Status Append(const v1::SampleChunk& chunk);
  absl::Status Close();
  std::int64_t rows() const { return rows_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ofstream out_;
  std::vector<std::string> signal_names_;
  std::vector<int> widths_;
  std::int64_t rows_{0};
  std::string buffer_;
};

}  // namespace armbench::client
