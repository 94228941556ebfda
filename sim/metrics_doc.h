#pragma once
// docs/metrics.md from the metric table: formula, norm, window and unit of every metric, so the
// page a user reads cannot drift from what the code computes (tests/sim/metrics_doc_test.cc
// fails when the file differs).

#include <string>

namespace armbench::sim {

/// The whole of docs/metrics.md, from kMetricTable and kStateMetricTable.
std::string MetricsMarkdown();

}  // namespace armbench::sim
