#include "client/figures/stability_figures.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string_view>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "sim/palette.h"
#include "client/figures/plots.h"

namespace armbench::client {
namespace {

using sim::GnuplotStyle;
using sim::LawStyle;
using sim::StyleOf;

// A data file's name: the script names it relative to its own directory, where gnuplot runs.
std::string DataName(const std::string& label, const char* study) {
  return absl::StrCat("stability_", label, "_", study, ".dat");
}

// The law of a Compare label: "proposed:k=50" and "proposed #2" are proposed's.
std::string LawOf(const std::string& label) {
  return label.substr(0, std::min(label.find(':'), label.find(' ')));
}

// The studies of `response` that ran, in order ("dt", "control_period"): a panel each, so that
// a skipped study leaves no empty half.
std::vector<const char*> StudiesDrawn(const v1::StabilityResponse& response) {
  std::vector<const char*> out;
  for (const char* study : {"dt", "control_period"}) {
    for (const v1::StabilityResult& result : response.results()) {
      const v1::StabilityStudy& st =
          std::string_view(study) == "dt" ? result.dt() : result.control_period();
      if (!st.variable().empty()) {
        out.push_back(study);
        break;
      }
    }
  }
  return out;
}

// A format's terminal for a figure `width` in wide and kHeight high (labels as they are: no
// enhanced text, max_abs_e_tail is not max subscript abs...).
// The figure's height [in], whatever its width.
constexpr double kHeight = 2.8;

std::string StabilityTerminal(const std::string& format, double width) {
  const double height = kHeight;
  if (format == "png") {
    return absl::StrFormat("set terminal pngcairo size %d,%d noenhanced font 'sans,8' fontscale "
                           "2.08333 linewidth 2.08333 background '#ffffff'",
                           static_cast<int>(std::lround(width * 150)),
                           static_cast<int>(std::lround(height * 150)));
  }
  if (format == "svg") {
    return absl::StrFormat("set terminal svg size %d,%d noenhanced font 'sans,8' background '#ffffff'",
                           static_cast<int>(std::lround(width * 72)),
                           static_cast<int>(std::lround(height * 72)));
  }
  if (format == "pdf") {
    return absl::StrFormat("set terminal pdfcairo size %gin,%gin noenhanced font 'sans,8'", width,
                           height);
  }
  return absl::StrFormat("set terminal cairolatex pdf input colortext size %gin,%gin", width, height);
}

// The metric with its unit for the study's plant (the server's, from the metric table).
std::string MetricLabel(const v1::StabilityResponse& response) {
  return response.metric_unit().empty()
             ? response.metric()
             : absl::StrCat(response.metric(), " [", response.metric_unit(), "]");
}

// When a run passes: "passes within 10% of the reference", "... within 0.001 rad of ...".
std::string PassRule(const v1::StabilityResponse& response) {
  if (response.relative_tolerance()) {
    return absl::StrFormat("passes within %g%% of the reference", 100 * response.tolerance());
  }
  return absl::StrFormat("passes within %g%s of the reference", response.tolerance(),
                         response.metric_unit().empty() ? "" : " " + response.metric_unit());
}

std::string StabilityFile(const std::string& format) {
  return format == "tex" ? "tex/stability.tex" : absl::StrCat("stability.", format);
}

}  // namespace

std::string StabilityScript(const v1::StabilityResponse& response,
                            const std::vector<std::string>& formats, double width_in) {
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
  const std::vector<const char*> studies = StudiesDrawn(response);
  std::string g =
      "# armbench stability figure; rerun with: gnuplot stability.gp (in this directory)\n"
      "set encoding utf8\n";
  // The layout in inches: the title's two lines and one legend above the panels (it takes no
  // width from them), the panels side by side.
  const double left = 0.8, right = 0.3, bottom = 0.6, top_band = 0.7, gap = 1.0;
  const std::size_t n = std::max<std::size_t>(studies.size(), 1);
  const auto panels = [&](const std::string& format) {
    const bool latex = format == "tex";
    const auto text = [&](const std::string& t) { return GnuplotQuoted(latex ? LatexEscaped(t) : t); };
    const std::string title_lines[] = {
        absl::StrCat("step-size study: ", response.metric(), " against the step"),
        PassRule(response)};
    const std::string title =
        latex ? GnuplotQuoted(absl::StrCat(LatexEscaped(title_lines[0]), "\\\\",
                                           LatexEscaped(title_lines[1])))
              : absl::StrCat("\"", title_lines[0], "\\n", title_lines[1], "\"");
    std::string s = absl::StrCat(
        StabilityTerminal(format, width_in), "\nset output ", GnuplotQuoted(StabilityFile(format)),
        absl::StrFormat("\nset multiplot layout 1,%d title %s margins %.4f,%.4f,%.4f,%.4f "
                        "spacing %.4f,0\n",
                        n, title, left / width_in, 1 - right / width_in, bottom / kHeight,
                        1 - top_band / kHeight, gap / width_in),
        "set logscale xy\nset format x ",
        latex ? "'$10^{%L}$'\nset format y '$10^{%L}$'" : "'%.0e'\nset format y '%.0e'",
        "\nset grid lc rgb '#dddddd'\nset tics nomirror out scale 0.5\nset border 3\n");
    bool first = true;
    for (const char* study : studies) {
      std::vector<std::string> lines;
      std::map<std::string, int> runs_of_law;
      for (const v1::StabilityResult& result : response.results()) {
        const v1::StabilityStudy& st =
            std::string_view(study) == "dt" ? result.dt() : result.control_period();
        const std::string law = LawOf(result.label());
        const LawStyle style = StyleOf(law, runs_of_law[law]++);
        if (st.variable().empty()) continue;
        const std::string data = GnuplotQuoted(DataName(result.label(), study));
        lines.push_back(absl::StrCat(data, " using 1:2 with linespoints pt 7 ps 0.5 lw 1.1 ",
                                     GnuplotStyle(style), " ",
                                     first ? absl::StrCat("title ", text(result.label())) : "notitle"));
        lines.push_back(absl::StrCat(data, " using 1:($3 > 0 ? ", top,
                                     " : NaN) with points pt 2 ps 1 lc rgb '", style.color,
                                     "' notitle"));
      }
      if (first) {
        // One legend for the panels, above them: the laws, and the mark of a diverged run.
        lines.push_back("NaN with points pt 2 ps 1 lc rgb '#000000' title " + text("diverged"));
        absl::StrAppend(&s, absl::StrFormat("set key at screen 0.5, screen %.4f center top "
                                            "vertical maxrows 1 Left reverse samplen 2.5 width 1\n",
                                            1 - 0.42 / kHeight));
      } else {
        absl::StrAppend(&s, "set key off\n");
      }
      const std::string x = std::string_view(study) == "dt" ? "dt [s]" : "control period [s]";
      absl::StrAppend(&s, "set xlabel ", text(x), "\nset ylabel ", text(MetricLabel(response)),
                      "\nplot ", absl::StrJoin(lines, ", \\\n     "), "\n");
      first = false;
    }
    return s + "unset multiplot\nunset output\n";
  };
  for (const std::string& format : formats) g += panels(format);
  return g;
}

absl::StatusOr<std::vector<std::string>> WriteStabilityFigures(
    const v1::StabilityResponse& response, const std::string& out_dir,
    const std::vector<std::string>& formats, double width_in, std::vector<std::string>* written) {
  const auto wrote = [&](const std::string& path) {
    if (written != nullptr && std::filesystem::exists(path)) written->push_back(path);
  };
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (std::find(formats.begin(), formats.end(), "tex") != formats.end()) {
    std::filesystem::create_directories(std::filesystem::path(out_dir) / "tex", ec);
  }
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
      RunGnuplot(out_dir, "stability.gp", StabilityScript(response, formats, width_in));
  wrote((std::filesystem::path(out_dir) / "stability.gp").string());
  wrote((std::filesystem::path(out_dir) / "gnuplot.log").string());
  std::vector<std::string> files;
  for (const std::string& ext : formats) {
    const std::string path = (std::filesystem::path(out_dir) / StabilityFile(ext)).string();
    if (std::filesystem::exists(path)) files.push_back(path);
  }
  if (written != nullptr) written->insert(written->end(), files.begin(), files.end());
  if (!drawn.ok()) return drawn;
  return files;
}

}  // namespace armbench::client
