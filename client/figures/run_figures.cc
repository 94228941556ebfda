#include "client/figures/run_figures.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/figures/figure_title.h"
#include "client/figures/plots.h"
#include "client/trajectory_csv.h"

namespace armbench::client {
namespace {

// A run's CSV as a series; its legend entry says what its label does not (`note`) and how it
// ended unless it completed.
PlotSeries SeriesOf(const RunRecord& run, const std::string& note) {
  PlotSeries series;
  const std::string label = note.empty() ? run.label : absl::StrCat(run.label, " (", note, ")");
  series.label = run.summary.reason() == v1::END_REASON_COMPLETED
                     ? label
                     : absl::StrFormat("%s (%s at t = %.3g s)", label,
                                       EndReasonName(run.summary.reason()),
                                       run.summary.end_time());
  series.law = ControllerName(run.header.scenario().controller());
  series.csv_path = run.csv_path;
  series.tail_csv_path = run.tail_csv_path;
  series.columns = CsvColumns(run.header);
  for (const v1::SignalInfo& signal : run.header.signals()) {
    series.signals.push_back({signal.name(), signal.unit(), signal.width(),
                              signal.shape() == v1::SIGNAL_SHAPE_PER_JOINT,
                              signal.source() == v1::SIGNAL_SOURCE_CONTROLLER});
  }
  series.end_time = run.summary.end_time();
  series.diverged = run.summary.reason() == v1::END_REASON_DIVERGED;
  return series;
}

// The figure set of the runs that recorded samples.
FigureSet SetOf(const RunFigureOptions& options, const v1::Preset* preset,
                const std::vector<RunRecord>& runs) {
  FigureSet set;
  set.out_dir = options.out_dir;
  set.formats = options.formats;
  set.size = options.size;
  set.window = options.window;
  FigureCaption caption = CaptionFigures(preset, options.scenario_file, runs);
  set.title = std::move(caption.title);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const RunRecord& run = runs[k];
    if (run.csv_path.empty() || run.rows == 0) continue;
    if (set.series.empty()) {
      set.dof = run.header.dof();
      const double duration = run.header.scenario().options().duration();
      if (duration >= 4.0) set.clip_before = 0.025 * duration;
      set.duration = duration;
    }
    if (!set.fault_time && run.summary.has_fault_time()) set.fault_time = run.summary.fault_time();
    set.series.push_back(SeriesOf(run, caption.label_notes[k]));
  }
  return set;
}

// Says which figures were drawn, and how to redraw them.
void ReportDrawn(const FigureSet& set, const FiguresWritten& figures) {
  for (const std::string& failure : figures.failures) {
    std::fprintf(stderr, "armbench: figure %s\n", failure.c_str());
  }
  std::vector<std::string> stems;
  for (const std::string& f : figures.files) {
    const std::string stem = std::filesystem::path(f).stem().string();
    if (std::find(stems.begin(), stems.end(), stem) == stems.end()) stems.push_back(stem);
  }
  if (!stems.empty()) {
    std::printf("figures: %s/{%s}.{%s}, drawn in %.2f s (redraw: cd %s && gnuplot plot.gp)\n",
                set.out_dir.c_str(), absl::StrJoin(stems, ",").c_str(),
                absl::StrJoin(set.formats, ",").c_str(), figures.seconds, set.out_dir.c_str());
  }
}

}  // namespace

std::vector<std::string> DrawRunFigures(const RunFigureOptions& options, const v1::Preset* preset,
                                        const std::vector<RunRecord>& runs) {
  const FigureSet set = SetOf(options, preset, runs);
  if (set.series.empty()) {
    std::fprintf(stderr, "armbench: note: no samples were recorded, so no figures\n");
    return {};
  }
  auto figures = WriteFigures(set);
  const std::filesystem::path dir(options.out_dir);
  const std::vector<std::string> scripts = {(dir / "plot.gp").string(),
                                            (dir / "gnuplot.log").string()};
  if (absl::IsNotFound(figures.status())) {
    std::fprintf(stderr,
                 "armbench: note: gnuplot not found (Debian: apt-get install gnuplot-nox); "
                 "no figures, data written to %s\n",
                 options.out_dir.c_str());
    return scripts;
  }
  if (!figures.ok()) {
    std::fprintf(stderr, "armbench: figures: %s\n",
                 std::string(figures.status().message()).c_str());
    return scripts;
  }
  ReportDrawn(set, *figures);
  std::vector<std::string> files = figures->files;
  files.insert(files.end(), figures->scripts.begin(), figures->scripts.end());
  files.insert(files.end(), scripts.begin(), scripts.end());
  return files;
}

}  // namespace armbench::client
