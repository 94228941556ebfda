#pragma once
// summary.json (written through protobuf's JSON mapping of a google.protobuf.Struct) and the
// metrics table printed by `compare`.
//
// summary.json of a run:  {label, controller, preset, run_id, server_version, end_reason, detail,
//   diverged_signal, end_time, steps, samples, wall_time_s, stream, stream_error, fault_time,
//   metrics{}, scenario{}, trajectory}
// summary.json of a comparison: {preset, stream, stream_error, controllers[], client_wall_time_s,
//   runs{label: <run>}, best{metric: [label, ...]}}   (every run tied for the best; see BestRuns)
// `stream` is how the stream ended (StreamEndName: complete, interrupted, cut off, rejected),
// `stream_error` why, when it did not complete. A stream rejected or cut off before any run's
// header leaves only {stream, stream_error}.

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "client/runner.h"

namespace armbench::client {

// Units, directions and the order of metrics come from the runs' headers (RunHeader.metrics, the
// server's metric table); the client keeps no list of its own. Only checks of names made before
// any run read the table itself (IsKnownMetric).

/// A metric's unit for tables and figures ("rad", "N·m"), as the runs' headers define it; empty
/// when dimensionless or undefined.
std::string MetricUnit(const std::vector<RunRecord>& runs, std::string_view metric);

/// True when a run of a registered controller may report the metric (sim::IsKnownMetricName:
/// the server's metric table and its laws' declared adaptive states), for checks made before any
/// run, such as a suite's expectations when it loads.
bool IsKnownMetric(std::string_view metric);
/// Every such metric, in the table's order (sim::KnownMetricNames).
std::vector<std::string> KnownMetrics();

/// True when the runs' headers define the metric as lower-is-better (errors, effort, times).
bool LowerIsBetter(const std::vector<RunRecord>& runs, std::string_view metric);

/// The metrics present in any run: in the headers' order, then any no header defines (sorted).
std::vector<std::string> MetricRows(const std::vector<RunRecord>& runs);

/// The labels of the best runs of a metric among completed runs, in run order: every run tied
/// with the lowest value. Empty when there is no basis for a ranking (not a lower-is-better
/// metric, fewer than two runs define it, or all of them tie). The table marks these runs and
/// summary.json's `best` lists them.
std::vector<std::string> BestRuns(const std::vector<RunRecord>& runs, const std::string& metric);

absl::Status WriteRunSummary(const std::string& path, const RunRecord& run,
                             double client_wall_time_s);
absl::Status WriteCompareSummary(const std::string& path, const std::string& preset,
                                 const std::vector<RunRecord>& runs, double client_wall_time_s,
                                 StreamEnd stream = StreamEnd::kComplete,
                                 const std::string& stream_error = "");
/// {stream, stream_error}: what a stream that delivered no run leaves.
absl::Status WriteStreamFailureSummary(const std::string& path, StreamEnd stream,
                                       const std::string& stream_error);

/// A run in one line: "proposed: completed at t = 20 s, 200000 steps, 2000 samples, 1.23 s wall"
/// (and the summary's detail in parentheses).
std::string DescribeRun(const RunRecord& run);

/// The comparison table: a row per metric, a column per run, the best of each row marked '*'.
std::string FormatMetricsTable(const std::vector<RunRecord>& runs);

}  // namespace armbench::client
