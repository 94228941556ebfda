#include "client/history_command.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "base/check.h"
#include "client/figures/history_figures.h"
#include "client/figures/plots.h"
#include "client/runner.h"
#include "client/stored_runs.h"
#include "client/summary.h"
#include "client/table.h"

namespace armbench::client {
namespace {

struct HistoryOptions {
  v1::RunFilter filter;
  std::vector<std::string> tags;     ///< --tag K=V
  std::vector<std::string> metrics;  ///< --metric; empty: rms_e
  int limit{100};
  std::string x{"commit"};           ///< commit or time
  std::string out_dir;               ///< figures; empty: none
  std::string formats{"png"};

  absl::Status Validate() const {
    if (absl::Status s = base::Check::AtLeast(base::FieldPath().Field("--limit"), limit, 1);
        !s.ok()) {
      return s;
    }
    for (const std::string& metric : metrics) {
      if (!IsKnownMetric(metric)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "--metric: unknown metric '", metric, "' (known: ", absl::StrJoin(KnownMetrics(), ", "),
            ")"));
      }
    }
    return absl::OkStatus();
  }
};

std::string Value(const v1::StoredRunEntry& e, const std::string& metric) {
  const auto it = e.metrics().find(metric);
  return it == e.metrics().end() ? "-" : absl::StrFormat("%.6g", it->second);
}

std::string Table(const std::vector<v1::StoredRunEntry>& runs,
                  const std::vector<std::string>& metrics) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> header = {"run", "start (UTC)", "commit", "preset", "label", "end"};
  header.insert(header.end(), metrics.begin(), metrics.end());
  rows.push_back(header);
  for (const v1::StoredRunEntry& e : runs) {
    std::vector<std::string> row = {e.run_id(), e.start_time(), CommitOf(e),
                                    e.preset().empty() ? "(inline)" : e.preset(), e.label(),
                                    EndReasonName(e.reason())};
    for (const std::string& metric : metrics) row.push_back(Value(e, metric));
    rows.push_back(std::move(row));
  }
  TableStyle style;
  style.rule_after_header = true;
  return FormatTable(rows, style);
}

// Each metric's points, oldest first.
std::vector<HistoryMetric> Trends(const std::vector<v1::StoredRunEntry>& runs,
                                  const std::vector<std::string>& metrics, bool by_commit) {
  std::vector<HistoryMetric> trends;
  for (const std::string& metric : metrics) {
    HistoryMetric& trend = trends.emplace_back();
    trend.name = metric;
    for (auto it = runs.rbegin(); it != runs.rend(); ++it) {
      const auto value = it->metrics().find(metric);
      if (value == it->metrics().end()) continue;
      trend.points.push_back(
          {by_commit ? CommitOf(*it) : it->start_time(), it->label(), value->second});
    }
  }
  return trends;
}

class HistoryCommand final : public Command {
 public:
  explicit HistoryCommand(CLI::App* app) : Command(app) {
    v1::RunFilter& f = options_.filter;
    app->add_option("--preset", *f.mutable_preset(), "runs of this preset");
    app->add_option("--controller", *f.mutable_controller(), "runs of this controller");
    app->add_option("--label", *f.mutable_label(), "runs with this label (a variant's)");
    app->add_option("--commit", *f.mutable_commit(),
                    "runs of this commit (their commit tag, or armbench's own commit)");
    app->add_option("--since", *f.mutable_since(), "runs started at or after (UTC ISO 8601)");
    app->add_option("--until", *f.mutable_until(), "runs started before (UTC ISO 8601)");
    app->add_option("--group", *f.mutable_group(), "runs of this study or suite (study:NAME)");
    app->add_option("--tag", options_.tags, "runs carrying KEY=VALUE (repeatable)");
    app->add_option("--metric", options_.metrics,
                    "a metric to show and draw (repeatable; default rms_e)");
    app->add_option("--limit", options_.limit, "at most this many runs, the newest")
        ->capture_default_str();
    app->add_option("--x", options_.x, "the figures' x axis: commit or time")
        ->capture_default_str()
        ->check(CLI::IsMember({"commit", "time"}));
    app->add_option("--out", options_.out_dir,
                    "draw a trend figure per metric into DIR (history_METRIC.png)");
    app->add_option("--formats", options_.formats, "figure formats, comma-separated: png, svg")
        ->capture_default_str();
  }

  absl::Status CheckUsage() override {
    if (options_.metrics.empty()) options_.metrics = {"rms_e"};
    if (absl::Status s = options_.Validate(); !s.ok()) return s;
    return ParseTags(options_.tags, "--tag", options_.filter.mutable_tags());
  }

  absl::StatusOr<Ending> Run(Connection& connection) override {
    auto runs = ListStoredRuns(connection, options_.filter, options_.limit);
    if (!runs.ok()) return runs.status();
    if (runs->empty()) {
      std::printf("no stored run matches\n");
      return Ending::kSuccess;
    }
    std::printf("%s", Table(*runs, options_.metrics).c_str());
    if (options_.out_dir.empty()) return Ending::kSuccess;
    auto formats = ParseFigureFormats(options_.formats, "--formats");
    if (!formats.ok()) return formats.status();
    const bool by_commit = options_.x == "commit";
    auto files = WriteHistoryFigures(Trends(*runs, options_.metrics, by_commit),
                                     by_commit ? "commit" : "start time (UTC)", options_.out_dir,
                                     *formats);
    if (!files.ok()) return files.status();
    std::printf("wrote %s\n", absl::StrJoin(*files, ", ").c_str());
    return Ending::kSuccess;
  }

 private:
  HistoryOptions options_;
};

}  // namespace

std::unique_ptr<Command> AddHistoryCommand(CLI::App& app) {
  return std::make_unique<HistoryCommand>(app.add_subcommand(
      "history", "the stored runs (a table; --out: a trend figure per metric)"));
}

}  // namespace armbench::client
