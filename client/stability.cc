#include "client/stability.h"

#include <optional>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "base/check.h"
#include "client/suite.h"
#include "client/table.h"

namespace armbench::client {
namespace {

std::string EndName(v1::EndReason reason) {
  switch (reason) {
    case v1::END_REASON_COMPLETED: return "completed";
    case v1::END_REASON_DIVERGED: return "diverged";
    case v1::END_REASON_CANCELLED: return "cancelled";
    default: return "?";
  }
}

std::string Seconds(bool has, double value) { return has ? absl::StrFormat("%.4g", value) : "-"; }

}  // namespace

absl::Status StabilitySettings::Validate() const {
  const base::FieldPath root;
  for (const auto& [flag, value] : {std::pair{"--dt-low", dt_low}, {"--dt-high", dt_high},
                                    {"--period-low", period_low}, {"--period-high", period_high},
                                    {"--resolution", resolution}}) {
    if (absl::Status s = base::Check::NonNegative(root.Field(flag), value); !s.ok()) return s;
  }
  if (tolerance.empty()) return absl::OkStatus();
  const std::optional<Tolerance> read = ReadTolerance(tolerance);
  if (!read || !(read->value > 0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--tolerance: must be a percentage > 0 (10%, of the reference run's metric) or a number "
        "> 0 (in the metric's unit), got '", tolerance, "'"));
  }
  return absl::OkStatus();
}

v1::StabilityRequest ToStabilityRequest(const v1::CompareRequest& compare,
                                        const StabilitySettings& s) {
  v1::StabilityRequest r;
  r.set_preset(compare.preset());
  *r.mutable_scene() = compare.scene();
  *r.mutable_faults() = compare.faults();
  *r.mutable_reference() = compare.reference();
  *r.mutable_options() = compare.options();
  *r.mutable_runs() = compare.runs();
  *r.mutable_set() = compare.set();
  if (s.dt_low > 0) r.mutable_dt()->set_low(s.dt_low);
  if (s.dt_high > 0) r.mutable_dt()->set_high(s.dt_high);
  if (s.period_low > 0) r.mutable_control_period()->set_low(s.period_low);
  if (s.period_high > 0) r.mutable_control_period()->set_high(s.period_high);
  r.set_skip_control_period(s.skip_control_period);
  r.set_metric(s.metric);
  if (const std::optional<Tolerance> t = ReadTolerance(s.tolerance)) {
    if (t->relative) {
      r.set_relative_tolerance(t->value);
    } else {
      r.set_tolerance(t->value);
    }
  }
  if (s.resolution > 0) r.set_resolution(s.resolution);
  return r;
}

std::string FormatStabilityTable(const v1::StabilityResponse& response) {
  const TableStyle kSummaryStyle{.indent = "", .right_align_after_first = false,
                                 .rule_after_header = true};
  const TableStyle kRunsStyle{.indent = "  ", .right_align_after_first = false,
                              .rule_after_header = false};
  std::vector<std::vector<std::string>> summary = {
      {"controller", "study", "largest passing [s]", "smallest failing [s]",
       absl::StrCat("reference ", response.metric()), "runs"}};
  std::string detail;
  for (const v1::StabilityResult& result : response.results()) {
    for (const v1::StabilityStudy* study : {&result.dt(), &result.control_period()}) {
      if (study->variable().empty()) continue;
      summary.push_back({result.label(), study->variable(),
                         Seconds(study->has_largest_passing(), study->largest_passing()),
                         Seconds(study->has_smallest_failing(), study->smallest_failing()),
                         study->has_reference_metric()
                             ? absl::StrFormat("%.4g", study->reference_metric())
                             : "-",
                         absl::StrCat(study->points_size())});
      std::vector<std::vector<std::string>> rows = {
          {study->variable() + " [s]", "end", response.metric(), "passes", "cause"}};
      for (const v1::StabilityPoint& p : study->points()) {
        rows.push_back({absl::StrFormat("%.4g", p.value()), EndName(p.reason()),
                        p.has_metric() ? absl::StrFormat("%.4g", p.metric()) : "-",
                        p.passes() ? "yes" : "no", p.cause().empty() ? "-" : p.cause()});
      }
      absl::StrAppend(&detail, "\n", result.label(), ", ", study->variable(), ": ",
                      study->note(), "\n", FormatTable(rows, kRunsStyle));
    }
  }
  return absl::StrCat(
      FormatTable(summary, kSummaryStyle),
      response.relative_tolerance()
          ? absl::StrFormat("(a run passes when it completes with |%s - reference| <= %g%% of "
                            "|reference|)\n",
                            response.metric(), 100 * response.tolerance())
          : absl::StrFormat("(a run passes when it completes with |%s - reference| <= %g%s)\n",
                            response.metric(), response.tolerance(),
                            response.metric_unit().empty() ? ""
                                                           : " " + response.metric_unit()),
      detail);
}

}  // namespace armbench::client
