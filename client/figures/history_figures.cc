#include "client/figures/history_figures.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "client/figures/plots.h"

namespace armbench::client {
namespace {

std::string DataName(const std::string& metric) { return absl::StrCat("history_", metric, ".dat"); }

// Every run's x position (oldest first) and tick; the series in first-seen order.
struct Layout {
  std::vector<std::string> ticks;
  std::vector<std::string> series;
};

Layout LayoutOf(const HistoryMetric& metric) {
  Layout layout;
  for (const HistoryPoint& p : metric.points) {
    if (layout.ticks.empty() || layout.ticks.back() != p.x) layout.ticks.push_back(p.x);
    if (std::find(layout.series.begin(), layout.series.end(), p.series) == layout.series.end()) {
      layout.series.push_back(p.series);
    }
  }
  return layout;
}

// One gnuplot data block per series ("index i"): x position, value, tick.
std::string DataFile(const HistoryMetric& metric, const Layout& layout) {
  std::string text;
  for (const std::string& series : layout.series) {
    absl::StrAppend(&text, "# ", series, "\n");
    int x = -1;
    std::string last_tick;
    for (const HistoryPoint& p : metric.points) {
      if (x < 0 || p.x != last_tick) {
        ++x;
        last_tick = p.x;
      }
      if (p.series != series) continue;
      // A data file's string in double quotes (a tick naming a commit or a time has none).
      absl::StrAppendFormat(&text, "%d %.17g \"%s\"\n", x, p.value,
                            absl::StrReplaceAll(p.x, {{"\"", "'"}}));
    }
    text += "\n\n";
  }
  return text;
}

std::string Script(const std::vector<HistoryMetric>& metrics, const std::string& x_label,
                   const std::vector<std::string>& formats) {
  std::string g = "set datafile missing 'NaN'\nset grid\nset key outside right top\n"
                  "set xtics rotate by -45 font ',8'\n";
  for (const std::string& format : formats) {
    absl::StrAppend(&g, format == "svg"
                            ? "set terminal svg size 1100,500 font 'sans,11' background '#ffffff'\n"
                            : "set terminal pngcairo size 1100,500 font 'sans,10'\n",
                    "set termoption noenhanced\n");
    for (const HistoryMetric& metric : metrics) {
      const Layout layout = LayoutOf(metric);
      if (layout.series.empty()) continue;
      std::vector<std::string> lines;
      for (std::size_t i = 0; i < layout.series.size(); ++i) {
        lines.push_back(absl::StrCat(GnuplotQuoted(DataName(metric.name)), " index ", i,
                                     " using 1:2:xtic(3) with linespoints title ",
                                     GnuplotQuoted(layout.series[i])));
      }
      absl::StrAppend(&g, "set output ", GnuplotQuoted(absl::StrCat("history_", metric.name, ".", format)),
                      "\nset title ", GnuplotQuoted(absl::StrCat(metric.name, " over the stored runs")),
                      "\nset xlabel ", GnuplotQuoted(x_label), "\nset ylabel ",
                      GnuplotQuoted(metric.unit.empty() ? metric.name
                                                        : absl::StrCat(metric.name, " [", metric.unit, "]")),
                      "\nplot ", absl::StrJoin(lines, ", \\\n     "), "\n");
    }
  }
  return g;
}

}  // namespace

absl::StatusOr<std::vector<std::string>> WriteHistoryFigures(
    const std::vector<HistoryMetric>& metrics, const std::string& x_label,
    const std::string& out_dir, const std::vector<std::string>& formats) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return absl::PermissionDeniedError(absl::StrCat(out_dir, ": ", ec.message()));
  for (const HistoryMetric& metric : metrics) {
    const std::string path = (std::filesystem::path(out_dir) / DataName(metric.name)).string();
    std::ofstream(path, std::ios::trunc) << DataFile(metric, LayoutOf(metric));
  }
  if (absl::Status s = RunGnuplot(out_dir, "history.gp", Script(metrics, x_label, formats));
      !s.ok()) {
    return s;
  }
  std::vector<std::string> files;
  for (const HistoryMetric& metric : metrics) {
    for (const std::string& format : formats) {
      const auto path =
          std::filesystem::path(out_dir) / absl::StrCat("history_", metric.name, ".", format);
      if (std::filesystem::exists(path)) files.push_back(path.string());
    }
  }
  return files;
}

}  // namespace armbench::client
