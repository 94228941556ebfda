#pragma once
// DIR/trajectory.mat (--export mat) beside trajectory.csv, a MATLAB 5 file (libmatio) of the same
// run: one variable per signal of the RunHeader, samples × width doubles (t is N×1, q is N×m; the
// regular samples, as trajectory.csv), `metrics` a struct of the summary's metrics (NaN: not
// computed), `units` a struct of the signals' units, `divergence_tail` a struct of the signals
// over a diverged run's full-rate tail (divergence_tail.csv; 0 rows when none came), and
// `scenario` the resolved scenario as a struct in the proto's field names (repeated messages as
// cell arrays of structs, enums by name). And, for Python's armbench.load(), the RunHeader and
// RunSummary as their serialized bytes (armbench_header, armbench_summary: uint8 vectors), the
// run's label and how its stream ended (armbench_label, armbench_stream, armbench_stream_error).

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

class TrajectoryMat {
 public:
  /// Keeps `path` and the header's signal layout; nothing is written before Close.
  void Open(const std::string& path, const v1::RunHeader& header, const std::string& label);
  /// Keeps the chunk's samples (checked against the header by TrajectoryCsv::Append first).
  void Append(const v1::SampleChunk& chunk);
  /// Keeps a divergence-tail chunk's samples (checked as Append's).
  void AppendTail(const v1::SampleChunk& chunk);
  /// Writes the file: the signals, the metrics of `summary`, the units, the scenario; `stream`
  /// how the run's stream ended ("complete", "cut off", …) and `stream_error` why.
  absl::Status Close(const v1::RunSummary& summary, const std::string& stream = "complete",
                     const std::string& stream_error = "");
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  v1::RunHeader header_;
  std::string label_;
  std::vector<std::vector<double>> values_;  // per signal, sample-major as the chunks carry them
  std::vector<std::vector<double>> tail_;    // the same for the divergence tail
  bool closed_{false};
};

}  // namespace armbench::client
