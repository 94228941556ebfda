#pragma once
// DIR/trajectory.csv from a run's stream: one row per sample, one column per signal component,
// header `t, q1..qn, dq1..dqn, q_ref1..q_refn, e1..en, s1..sn, u1..un, ua1..uan, rho1..rhon,
// zeta, theta_hat, hbar` (the RunHeader's signal order; u_a's columns are named ua1..uan).

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

/// Column names of the signals: scalars (t, zeta, theta_hat, hbar) by name, joint vectors by name
/// and 1-based joint index (q1, q2, …; u_a → ua1, …).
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
