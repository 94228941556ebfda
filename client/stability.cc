#include "client/stability.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/plots.h"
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

// A data file's name: the script names it relative to its own directory, where gnuplot runs.
std::string DataName(const std::string& label, const char* study) {
  return absl::StrCat("stability_", label, "_", study, ".dat");
}

// A gnuplot single-quoted string.
std::string Quote(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

constexpr const char* kColors[] = {"#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00"};

}  // namespace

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
  if (s.tolerance > 0) r.set_tolerance(s.tolerance);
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
      absl::StrFormat("(a run passes when it completes with |%s - reference| <= %g)\n",
                      response.metric(), response.tolerance()),
      detail);
}

std::string StabilityScript(const v1::StabilityResponse& response,
                            const std::vector<std::string>& formats) {
  // Diverged runs have no metric: drawn as crosses along the top of the panel.
  double top = 0;
  for (const v1::StabilityResult& result : response.results()) {
    for (const v1::StabilityStudy* study : {&result.dt(), &result.control_period()}) {
      for (const v1::StabilityPoint& p : study->points()) {
        if (p.has_metric() && std::isfinite(p.metric())) top = std::max(top, p.metric());
      }
    }
  }
  top = top > 0 ? top * 3 : 1;
  std::string g =
      "# armbench stability figure; rerun with: gnuplot stability.gp (in this directory)\n";
  const auto panels = [&](const std::string& terminal, const std::string& path) {
    std::string s = absl::StrCat(terminal, "\nset output ", Quote(path),
                                 "\nset multiplot layout 1,2 title 'step-size study: ",
                                 response.metric(), " vs step (crosses: diverged)'\n"
                                 "set termoption noenhanced\nset logscale xy\nset format x '%.0e'\n"
                                 "set grid\nset key top left\n");
    for (const char* study : {"dt", "control_period"}) {
      std::vector<std::string> lines;
      std::size_t i = 0;
      for (const v1::StabilityResult& result : response.results()) {
        const v1::StabilityStudy& st =
            std::string_view(study) == "dt" ? result.dt() : result.control_period();
        if (st.variable().empty()) continue;
        const std::string color = kColors[i++ % (sizeof(kColors) / sizeof(kColors[0]))];
        const std::string data = Quote(DataName(result.label(), study));
        lines.push_back(absl::StrCat(data, " using 1:2 with linespoints pt 7 lc rgb '", color,
                                     "' title ", Quote(result.label())));
        lines.push_back(absl::StrCat(data, " using 1:($3 > 0 ? ", top,
                                     " : NaN) with points pt 2 ps 1.5 lc rgb '", color,
                                     "' notitle"));
      }
      if (lines.empty()) continue;
      absl::StrAppend(&s, "set xlabel '", study, " [s]'\nset ylabel '", response.metric(),
                      "'\nplot ", absl::StrJoin(lines, ", \\\n     "), "\n");
    }
    return s + "unset multiplot\n";
  };
  for (const std::string& format : formats) {
    g += panels(format == "svg" ? "set terminal svg size 1200,500 font 'sans,11' background '#ffffff'"
                                : "set terminal pngcairo size 1200,500 font 'sans,10'",
                absl::StrCat("stability.", format));
  }
  return g;
}

absl::StatusOr<std::vector<std::string>> WriteStabilityFigures(
    const v1::StabilityResponse& response, const std::string& out_dir,
    const std::vector<std::string>& formats, std::vector<std::string>* written) {
  const auto wrote = [&](const std::string& path) {
    if (written != nullptr && std::filesystem::exists(path)) written->push_back(path);
  };
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  for (const v1::StabilityResult& result : response.results()) {
    for (const char* study : {"dt", "control_period"}) {
      const v1::StabilityStudy& st =
          std::string_view(study) == "dt" ? result.dt() : result.control_period();
      if (st.variable().empty()) continue;
      const std::string path =
          (std::filesystem::path(out_dir) / DataName(result.label(), study)).string();
      std::ofstream data(path, std::ios::trunc);
      data << "# value metric diverged\n";
      for (const v1::StabilityPoint& p : st.points()) {
        data << absl::StrFormat("%.17g %s %d\n", p.value(),
                                p.has_metric() ? absl::StrFormat("%.17g", p.metric()) : "NaN",
                                p.reason() == v1::END_REASON_DIVERGED ? 1 : 0);
      }
      wrote(path);
      if (!data) return absl::PermissionDeniedError(absl::StrCat(path, ": cannot write"));
    }
  }
  const absl::Status drawn = RunGnuplot(out_dir, "stability.gp", StabilityScript(response, formats));
  wrote((std::filesystem::path(out_dir) / "stability.gp").string());
  wrote((std::filesystem::path(out_dir) / "gnuplot.log").string());
  std::vector<std::string> files;
  for (const std::string& ext : formats) {
    const std::string path = (std::filesystem::path(out_dir) / absl::StrCat("stability.", ext)).string();
    if (std::filesystem::exists(path)) files.push_back(path);
  }
  if (written != nullptr) written->insert(written->end(), files.begin(), files.end());
  if (!drawn.ok()) return drawn;
  return files;
}

}  // namespace armbench::client
