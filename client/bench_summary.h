#pragma once
// The summary.json of `armbench bench --out DIR`, and the same file read back as a --baseline:
//   {suite, cases: {CASE: {runs: {LABEL: {end_reason, end_time, detail, metrics{}}}}}}

#include <google/protobuf/struct.pb.h>

#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/runner.h"

namespace armbench::client {

/// A bench summary.json: case → label → the run's end and metrics.
using BenchRuns = std::map<std::string, std::map<std::string, RunRecord>>;

/// Reads an earlier run's summary.json; errors name --baseline and the file.
absl::StatusOr<BenchRuns> LoadBenchSummary(const std::string& path);

class BenchSummary {
 public:
  explicit BenchSummary(const std::string& suite);
  /// Records a case's runs.
  void AddCase(const std::string& name, const std::vector<RunRecord>& runs);
  /// Writes DIR/summary.json (DIR created); its path.
  absl::StatusOr<std::string> Write(const std::string& dir) const;

 private:
  google::protobuf::Struct root_;
};

}  // namespace armbench::client
