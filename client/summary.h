#pragma once
// summary.json (written through protobuf's JSON mapping of a google.protobuf.Struct) and the
// metrics table printed by `compare`.
//
// summary.json of a run:  {label, controller, preset, run_id, server_version, end_reason, detail,
//   diverged_signal, end_time, steps, samples, wall_time_s, fault_time, metrics{}, scenario{},
//   trajectory}
// summary.json of a comparison: {preset, controllers[], client_wall_time_s, runs{label: <run>},
//   best{metric: [label, ...]}}   (every run tied for the best; see BestRuns)

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "client/runner.h"

namespace armbench::client {

/// A metric's unit for tables and figures ("rad", "N·m"); empty when dimensionless or unknown.
std::string_view MetricUnit(std::string_view metric);

/// True when the metric table has the metric.
bool IsKnownMetric(std::string_view metric);
/// Every metric of the table, in its order.
std::vector<std::string> KnownMetrics();

/// True when lower values of the metric are better (errors, effort, times).
bool LowerIsBetter(std::string_view metric);

/// The metrics present in any run, the documented ones first in their documented order.
std::vector<std::string> MetricRows(const std::vector<RunRecord>& runs);

/// The labels of the best runs of a metric among completed runs, in run order: every run tied
/// with the lowest value. Empty when there is no basis for a ranking (not a lower-is-better
/// metric, fewer than two runs define it, or all of them tie). The table marks these runs and
/// summary.json's `best` lists them.
std::vector<std::string> BestRuns(const std::vector<RunRecord>& runs, const std::string& metric);

absl::Status WriteRunSummary(const std::string& path, const RunRecord& run,
                             double client_wall_time_s);
absl::Status WriteCompareSummary(const std::string& path, const std::string& preset,
                                 const std::vector<RunRecord>& runs, double client_wall_time_s);

/// The comparison table: a row per metric, a column per run, the best of each row marked '*'.
std::string FormatMetricsTable(const std::vector<RunRecord>& runs);

}  // namespace armbench::client
