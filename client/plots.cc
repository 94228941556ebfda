#include "client/plots.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/str_split.h"

extern char** environ;

namespace armbench::client {
namespace {

// A gnuplot single-quoted string (only ' needs escaping, as '').
std::string Quote(const std::string& text) {
  return absl::StrCat("'", absl::StrReplaceAll(text, {{"'", "''"}}), "'");
}

// The 1-based CSV column of `name` in a series' file; 0 when it has none.
int Column(const PlotSeries& series, const std::string& name) {
  const auto it = std::find(series.columns.begin(), series.columns.end(), name);
  return it == series.columns.end() ? 0 : static_cast<int>(it - series.columns.begin()) + 1;
}

// The signal `name` of the first series that records it; null when none does.
const PlotSignal* FindSignal(const FigureSet& set, const std::string& name) {
  for (const PlotSeries& series : set.series) {
    for (const PlotSignal& signal : series.signals) {
      if (signal.name == name) return &signal;
    }
  }
  return nullptr;
}

// A signal name as gnuplot's enhanced text shows it literally (theta_hat, not theta subscript h).
std::string Literal(const std::string& name) {
  return absl::StrReplaceAll(name, {{"_", "\\_"}});
}

// "label [unit]", or the label alone when dimensionless; `label` is enhanced text (e_1: e₁).
std::string Label(const std::string& label, const std::string& unit) {
  return unit.empty() ? label : absl::StrCat(label, " [", unit, "]");
}

constexpr const char* kColors[] = {"#0072b2", "#d55e00", "#009e73", "#cc79a7",
                                   "#e69f00", "#56b4e9", "#000000", "#f0e442"};

std::string Line(const PlotSeries& s, std::size_t i, const std::string& using_expr) {
  return absl::StrCat(Quote(s.csv_path), " skip 1 using ", using_expr, " with lines lw 1.5 lc rgb '",
                      kColors[i % (sizeof(kColors) / sizeof(kColors[0]))], "' title ",
                      Quote(s.label), " noenhanced");
}

struct Panel {
  std::string ylabel;
  std::vector<std::string> lines;  // plot elements
  bool log_y{false};
  bool key{false};                 // draw the legend on this panel
  std::string range;               // gnuplot commands that set the y range; empty: autoscale
};

// Commands that set the y range of CSV column `column` to what the series reach after t >= from
// (so that an initial transient does not flatten the rest of the plot).
// Only runs whose samples reach min_end_time count: a run that diverged at once has no such
// points (and its blow-up would flatten the others anyway).
std::string RangeAfter(const FigureSet& set, const std::string& column_name, double from,
                       double min_end_time) {
  std::string g = "set autoscale y\n";  // stats ignores points outside the current range
  bool any = false;
  for (std::size_t k = 0; k < set.series.size(); ++k) {
    const int column = Column(set.series[k], column_name);
    if (set.series[k].end_time < min_end_time || column == 0) continue;
    absl::StrAppend(&g, "stats ", Quote(set.series[k].csv_path), " skip 1 using (($1 >= ", from,
                    ") ? $", column, " : NaN) nooutput name 'S", k, "'\n");
    absl::StrAppend(&g, !any ? absl::StrCat("ymin = S", k, "_min; ymax = S", k, "_max\n")
                               : absl::StrCat("ymin = (S", k, "_min < ymin) ? S", k,
                                              "_min : ymin; ymax = (S", k, "_max > ymax) ? S", k,
                                              "_max : ymax\n"));
    any = true;
  }
  if (!any) return "";
  absl::StrAppend(&g, "pad = 0.05 * (ymax - ymin) + 1e-9 * (abs(ymax) + 1)\n",
                  "set yrange [ymin - pad : ymax + pad]\n");
  return g;
}

// One figure: panels stacked vertically, the time axis labelled on the bottom panel.
std::string Figure(const FigureSet& set, const std::string& name, const std::string& title,
                   const std::vector<Panel>& panels, const std::string& terminal) {
  std::string g;
  absl::StrAppend(&g, terminal, "\n");
  absl::StrAppend(&g, "set output ", Quote(name), "\n");
  absl::StrAppend(&g, "set multiplot layout ", panels.size(), ",1 title ",
                  Quote(absl::StrCat(set.title, ": ", title)), " noenhanced\n");
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const Panel& panel = panels[p];
    absl::StrAppend(&g, "set ylabel ", Quote(panel.ylabel), "\n");
    absl::StrAppend(&g, "set xlabel ", Quote(p + 1 == panels.size() ? "t [s]" : ""), "\n");
    absl::StrAppend(&g, panel.log_y ? "set logscale y\nset format y '10^{%L}'\n"
                                    : "unset logscale y\nset format y '% g'\n");
    absl::StrAppend(&g, "set key ", panel.key ? "top right box opaque" : "off", "\n");
    absl::StrAppend(&g, panel.range.empty() ? "set autoscale y\n" : panel.range);
    absl::StrAppend(&g, "plot ", absl::StrJoin(panel.lines, ", \\\n     "), "\n");
  }
  absl::StrAppend(&g, "unset multiplot\nunset output\n");
  return g;
}

std::string OutPath(const FigureSet& set, const std::string& stem, const std::string& ext) {
  return (std::filesystem::path(set.out_dir) / absl::StrCat(stem, ".", ext)).string();
}

}  // namespace

std::string FindGnuplot() {
  if (const char* env = std::getenv("ARMBENCH_GNUPLOT")) {
    const std::string path = env;
    return !path.empty() && ::access(path.c_str(), X_OK) == 0 ? path : "";
  }
  const char* path_env = std::getenv("PATH");
  for (absl::string_view dir : absl::StrSplit(path_env ? path_env : "/usr/bin:/bin", ':')) {
    if (dir.empty()) continue;
    const std::string candidate = absl::StrCat(dir, "/gnuplot");
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return "";
}

namespace {

struct FigureSpec {
  std::string stem;
  std::string title;
  std::vector<Panel> panels;
};

// A line for every series that records CSV column `column`.
void AddLines(const FigureSet& set, const std::string& column, Panel& panel) {
  for (std::size_t k = 0; k < set.series.size(); ++k) {
    const int c = Column(set.series[k], column);
    if (c > 0) panel.lines.push_back(Line(set.series[k], k, absl::StrCat("1:", c)));
  }
}

// The signals the runs' controllers declare, in first-seen order.
std::vector<const PlotSignal*> ControllerSignals(const FigureSet& set) {
  std::vector<const PlotSignal*> out;
  for (const PlotSeries& series : set.series) {
    for (const PlotSignal& signal : series.signals) {
      if (!signal.from_controller) continue;
      if (std::none_of(out.begin(), out.end(),
                       [&](const PlotSignal* s) { return s->name == signal.name; })) {
        out.push_back(&signal);
      }
    }
  }
  return out;
}

std::vector<FigureSpec> Figures(const FigureSet& set) {
  const int m = set.dof;
  std::vector<FigureSpec> figures;
  const PlotSignal* e_signal = FindSignal(set, "e");
  const PlotSignal* u_signal = FindSignal(set, "u");
  const std::string e_unit = e_signal ? e_signal->unit : "";
  const std::string u_unit = u_signal ? u_signal->unit : "";

  FigureSpec error{"tracking_error", "tracking error e = q - q_d per joint", {}};
  FigureSpec input{"control_input",
                   set.clip_before > 0
                       ? absl::StrCat("control input u per joint (y range from t = ",
                                      set.clip_before, " s: the initial transient is clipped)")
                       : "control input u per joint (band: min/max over each sample's window)",
                   {}};
  for (int i = 1; i <= m; ++i) {
    Panel e{Label(absl::StrCat("e_", i), e_unit), {}, false, i == 1, ""};
    Panel u{Label(absl::StrCat("u_", i), u_unit), {}, false, i == 1, ""};
    if (set.clip_before > 0) {
      u.range = RangeAfter(set, absl::StrCat("u", i), set.clip_before, 2 * set.clip_before);
    }
    AddLines(set, absl::StrCat("e", i), e);
    // u's envelope band over each sample's decimation window under its line: chattering at the
    // step rate shows at its true width, not aliased by the decimation.
    for (std::size_t k = 0; k < set.series.size(); ++k) {
      const int low = Column(set.series[k], absl::StrCat("u_min", i));
      const int high = Column(set.series[k], absl::StrCat("u_max", i));
      if (low == 0 || high == 0) continue;
      u.lines.push_back(absl::StrCat(Quote(set.series[k].csv_path), " skip 1 using 1:", low, ":",
                                     high, " with filledcurves fs transparent solid 0.25 "
                                     "noborder lc rgb '",
                                     kColors[k % (sizeof(kColors) / sizeof(kColors[0]))],
                                     "' notitle"));
    }
    AddLines(set, absl::StrCat("u", i), u);
    error.panels.push_back(e);
    input.panels.push_back(u);
  }
  figures.push_back(error);
  figures.push_back(input);

  Panel e_norm{Label("‖e‖", e_unit), {}, true, true, ""};
  for (std::size_t k = 0; k < set.series.size(); ++k) {
    std::vector<std::string> squares;
    for (int i = 1; i <= m; ++i) {
      squares.push_back(absl::StrCat("$", Column(set.series[k], absl::StrCat("e", i)), "**2"));
    }
    e_norm.lines.push_back(Line(set.series[k], k,
                                absl::StrCat("1:(sqrt(", absl::StrJoin(squares, "+"), "))")));
  }
  figures.push_back({"error_norm", "tracking error norm ‖e‖ (log scale)", {e_norm}});

  // The controllers' own signals, as their headers declare them: the scalars in one figure, one
  // figure per per-joint signal. A run that diverged early would set a panel's scale with its
  // blow-up: when one did, the panels are scaled to the runs that got at least halfway.
  double longest = 0;
  for (const PlotSeries& s : set.series) longest = std::max(longest, s.end_time);
  const bool some_diverged = std::any_of(set.series.begin(), set.series.end(),
                                         [&](const PlotSeries& s) { return s.end_time < 0.5 * longest; });
  FigureSpec scalars{"adaptive_states", "", {}};
  std::vector<std::string> scalar_names;
  for (const PlotSignal* signal : ControllerSignals(set)) {
    if (!signal->per_joint) {
      Panel panel{Label(Literal(signal->name), signal->unit), {}, false, true, ""};
      AddLines(set, signal->name, panel);
      if (some_diverged) panel.range = RangeAfter(set, signal->name, 0.0, 0.5 * longest);
      scalars.panels.push_back(panel);
      scalar_names.push_back(signal->name);
      continue;
    }
    FigureSpec vector{signal->name, absl::StrCat("controller signal ", signal->name, " per joint"),
                      {}};
    for (int i = 1; i <= m; ++i) {
      const std::string column = absl::StrCat(signal->name, i);
      Panel panel{Label(absl::StrCat(Literal(signal->name), "_", i), signal->unit), {}, false,
                  i == 1, ""};
      AddLines(set, column, panel);
      if (some_diverged) panel.range = RangeAfter(set, column, 0.0, 0.5 * longest);
      vector.panels.push_back(panel);
    }
    figures.push_back(vector);
  }
  if (!scalars.panels.empty()) {
    scalars.title = absl::StrCat("controller states: ", absl::StrJoin(scalar_names, ", "));
    figures.push_back(scalars);
  }
  return figures;
}

}  // namespace

std::vector<std::string> FigureStems(const FigureSet& set) {
  std::vector<std::string> stems;
  for (const FigureSpec& f : Figures(set)) stems.push_back(f.stem);
  return stems;
}

std::string GnuplotScript(const FigureSet& set) {
  const std::vector<FigureSpec> figures = Figures(set);
  std::string g = "# armbench figures; rerun with: gnuplot plot.gp\n"
                  "set encoding utf8\nset datafile separator ','\nset grid\n"
                  "set tics nomirror\nset border 3\nset lmargin 12\n";
  if (set.fault_time) {
    absl::StrAppend(&g, "set arrow 1 from ", *set.fault_time, ", graph 0 to ", *set.fault_time,
                    ", graph 1 nohead dt 2 lw 1.2 lc rgb '#888888' front\n",
                    "set label 1 'fault' at ", *set.fault_time,
                    ", graph 0.92 offset 0.6,0 tc rgb '#666666' front\n");
  }
  for (const FigureSpec& figure : figures) {
    const std::vector<Panel>& panels = figure.panels;
    const int height = static_cast<int>(std::max<std::size_t>(panels.size(), 1) * 260 + 60);
    g += Figure(set, OutPath(set, figure.stem, "png"), figure.title, panels,
                absl::StrCat("set terminal pngcairo size 1000,", height,
                             " enhanced font 'sans,10' linewidth 1"));
    g += Figure(set, OutPath(set, figure.stem, "svg"), figure.title, panels,
                absl::StrCat("set terminal svg size 1000,", height,
                             " enhanced font 'sans,11' background '#ffffff'"));
  }
  return g;
}

absl::Status RunGnuplot(const std::string& out_dir, const std::string& script_name,
                        const std::string& script_text) {
  const std::string gnuplot = FindGnuplot();
  if (gnuplot.empty()) return absl::NotFoundError("gnuplot not found");
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  const std::string script_path = (std::filesystem::path(out_dir) / script_name).string();
  const std::string log_path = (std::filesystem::path(out_dir) / "gnuplot.log").string();
  {
    std::ofstream script(script_path, std::ios::trunc);
    script << script_text;
    if (!script) return absl::PermissionDeniedError(absl::StrCat(script_path, ": cannot write"));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> args = {gnuplot, script_path};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, gnuplot.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return absl::NotFoundError(absl::StrCat("cannot start ", gnuplot));
  int wstatus = 0;
  while (::waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0) {
    return absl::InternalError(absl::StrCat("gnuplot failed (see ", log_path, ")"));
  }
  std::error_code ignored;
  if (std::filesystem::file_size(log_path, ignored) == 0) std::filesystem::remove(log_path, ignored);
  return absl::OkStatus();
}

absl::StatusOr<std::vector<std::string>> WriteFigures(const FigureSet& set) {
  if (absl::Status status = RunGnuplot(set.out_dir, "plot.gp", GnuplotScript(set)); !status.ok()) {
    return status;
  }
  std::vector<std::string> files;
  for (const std::string& stem : FigureStems(set)) {
    for (const char* ext : {"png", "svg"}) {
      const std::string path = OutPath(set, stem, ext);
      if (std::filesystem::exists(path)) files.push_back(path);
    }
  }
  return files;
}

}  // namespace armbench::client
