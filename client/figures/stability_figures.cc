#include "client/figures/stability_figures.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string_view>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/figures/plots.h"

namespace armbench::client {
namespace {

// A data file's name: the script names it relative to its own directory, where gnuplot runs.
std::string DataName(const std::string& label, const char* study) {
  return absl::StrCat("stability_", label, "_", study, ".dat");
}

constexpr const char* kColors[] = {"#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00"};

}  // namespace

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
    std::string s = absl::StrCat(terminal, "\nset output ", GnuplotQuoted(path),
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
        const std::string data = GnuplotQuoted(DataName(result.label(), study));
        lines.push_back(absl::StrCat(data, " using 1:2 with linespoints pt 7 lc rgb '", color,
                                     "' title ", GnuplotQuoted(result.label())));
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
    g += panels(format == "svg"
                    ? "set terminal svg size 1200,500 font 'sans,11' background '#ffffff'"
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
  const absl::Status drawn =
      RunGnuplot(out_dir, "stability.gp", StabilityScript(response, formats));
  wrote((std::filesystem::path(out_dir) / "stability.gp").string());
  wrote((std::filesystem::path(out_dir) / "gnuplot.log").string());
  std::vector<std::string> files;
  for (const std::string& ext : formats) {
    const std::string path =
        (std::filesystem::path(out_dir) / absl::StrCat("stability.", ext)).string();
    if (std::filesystem::exists(path)) files.push_back(path);
  }
  if (written != nullptr) written->insert(written->end(), files.begin(), files.end());
  if (!drawn.ok()) return drawn;
  return files;
}

}  // namespace armbench::client
