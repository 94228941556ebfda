#include "client/commands.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/plots.h"
#include "client/progress.h"
#include "client/runner.h"
#include "client/scenario_file.h"
#include "client/suite.h"
#include "client/summary.h"
#include "client/table.h"
#include "client/trajectory_csv.h"

namespace armbench::client {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The server's presets, fetched on first use and reused for the rest of the command (one
// ListPresets call however many times a command asks).
class PresetCatalog {
 public:
  explicit PresetCatalog(Connection& connection) : connection_(connection) {}

  absl::StatusOr<const v1::ListPresetsResponse*> All() {
    if (!fetched_) fetched_ = Fetch();
    if (!fetched_->ok()) return fetched_->status();
    return &**fetched_;
  }

  /// The preset, or an error naming the known ones.
  absl::StatusOr<const v1::Preset*> Find(const std::string& name) {
    auto all = All();
    if (!all.ok()) return all.status();
    std::vector<std::string> names;
    for (const v1::Preset& preset : (*all)->presets()) {
      if (preset.name() == name) return &preset;
      names.push_back(preset.name());
    }
    return absl::InvalidArgumentError(absl::StrCat("unknown preset '", name, "' (known: ",
                                                   absl::StrJoin(names, ", "), ")"));
  }

 private:
  absl::StatusOr<v1::ListPresetsResponse> Fetch() {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    v1::ListPresetsResponse response;
    const grpc::Status status =
        connection_.stub().ListPresets(&context, v1::ListPresetsRequest(), &response);
    if (!status.ok()) return RpcError(status, connection_.target());
    return response;
  }

  Connection& connection_;
  std::optional<absl::StatusOr<v1::ListPresetsResponse>> fetched_;
};

// The preset's resolved request as a YAML tree (for --set paths into its lists).
PresetTreeFn PresetTrees(PresetCatalog& presets) {
  return [&presets](const std::string& name) -> absl::StatusOr<YAML::Node> {
    auto found = presets.Find(name);
    if (!found.ok()) return found.status();
    return MessageToYaml((*found)->scenario());
  };
}

absl::Status MakeDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return absl::PermissionDeniedError(absl::StrCat(dir, ": ", ec.message()));
  return absl::OkStatus();
}

// What run and compare do between building the request and streaming it: a clear error for
// an unknown preset before anything is written, --sample-rate at the request's physics step (its
// own, else its preset's, else the default), the output directory.
template <typename Request>
absl::StatusOr<StreamOptions> Prepare(PresetCatalog& presets, Request& request,
                                      const OutputOptions& output, const std::string& label) {
  const v1::Preset* preset = nullptr;
  if (!request.preset().empty()) {
    auto found = presets.Find(request.preset());
    if (!found.ok()) return found.status();
    preset = *found;
  }
  if (output.sample_rate_hz > 0) {
    const v1::RunOptions& options = request.options();
    const double dt = options.has_dt() ? options.dt()
                      : preset        ? preset->scenario().options().dt()
                                      : 1e-4;
    ApplySampleRate(output.sample_rate_hz, dt, request.mutable_options());
  }
  if (auto status = MakeDir(output.out_dir); !status.ok()) return status;
  StreamOptions stream;
  stream.out_dir = output.out_dir;
  stream.progress = output.progress && Progress::StderrIsTerminal();
  stream.progress_label = label;
  return stream;
}

void Figures(const std::string& out_dir, const std::string& title,
             const std::vector<RunRecord>& runs) {
  FigureSet set;
  set.out_dir = out_dir;
  set.title = title;
  for (const RunRecord& run : runs) {
    if (run.csv_path.empty() || run.rows == 0) continue;
    if (set.columns.empty()) {
      set.columns = CsvColumns(run.header);
      set.dof = run.header.dof();
      const double duration = run.header.scenario().options().duration();
      if (duration >= 4.0) set.clip_before = 0.025 * duration;
    }
    if (!set.fault_time && run.summary.has_fault_time()) set.fault_time = run.summary.fault_time();
    PlotSeries series;
    series.label = run.summary.reason() == v1::END_REASON_COMPLETED
                       ? run.label
                       : absl::StrFormat("%s (%s at t = %.3g s)", run.label,
                                         EndReasonName(run.summary.reason()),
                                         run.summary.end_time());
    series.csv_path = run.csv_path;
    series.has_zeta = run.summary.metrics().contains("max_zeta");
    series.has_theta_hat = run.summary.metrics().contains("max_theta_hat");
    series.end_time = run.summary.end_time();
    set.series.push_back(series);
  }
  if (set.series.empty()) {
    std::fprintf(stderr, "armbench: note: no samples were recorded, so no figures\n");
    return;
  }
  auto files = WriteFigures(set);
  if (absl::IsNotFound(files.status())) {
    std::fprintf(stderr,
                 "armbench: note: gnuplot not found (Debian: apt-get install gnuplot-nox); "
                 "figures skipped, data written to %s\n",
                 out_dir.c_str());
    return;
  }
  if (!files.ok()) {
    std::fprintf(stderr, "armbench: note: %s; figures skipped, data written to %s\n",
                 std::string(files.status().message()).c_str(), out_dir.c_str());
    return;
  }
  std::vector<std::string> stems;
  for (const std::string& f : *files) {
    const std::string stem = std::filesystem::path(f).stem().string();
    if (stems.empty() || stems.back() != stem) stems.push_back(stem);
  }
  std::printf("figures: %s/{%s}.{png,svg}\n", out_dir.c_str(), absl::StrJoin(stems, ",").c_str());
}

std::string Describe(const RunRecord& run) {
  const v1::RunSummary& s = run.summary;
  return absl::StrFormat("%s: %s at t = %g s, %d steps, %d samples, %.2f s wall%s", run.label,
                         EndReasonName(s.reason()), s.end_time(), s.steps(), s.samples(),
                         s.wall_time_s(), s.detail().empty() ? "" : absl::StrCat(" (", s.detail(), ")"));
}

}  // namespace

absl::StatusOr<int> ListPresets(Connection& connection) {
  PresetCatalog catalog(connection);
  auto presets = catalog.All();
  if (!presets.ok()) return presets.status();
  std::vector<std::vector<std::string>> rows = {{"NAME", "DOF", "CONTROLLER", "DURATION", "DESCRIPTION"}};
  for (const v1::Preset& p : (*presets)->presets()) {
    rows.push_back({p.name(), absl::StrCat(p.scenario().scene().q0_size()),
                    ControllerName(p.scenario().controller()),
                    absl::StrCat(p.scenario().options().duration(), " s"), p.description()});
  }
  std::fputs(FormatTable(rows).c_str(), stdout);
  return 0;
}

absl::StatusOr<int> ListControllers(Connection& connection, const std::string& preset) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  v1::ListControllersRequest request;
  request.set_preset(preset);
  v1::ListControllersResponse response;
  const grpc::Status status = connection.stub().ListControllers(&context, request, &response);
  if (!status.ok()) return RpcError(status, connection.target());
  std::string out;
  for (const v1::ControllerInfo& c : response.controllers()) {
    absl::StrAppend(&out, c.name(), " — ", c.description(), "\n");
    std::vector<std::vector<std::string>> rows = {{"PARAMETER", "DEFAULT", "BOUNDS", "UNIT", "DOC"}};
    for (const v1::ParamInfo& p : c.params()) {
      rows.push_back({p.name(), p.default_value().empty() ? "\"\"" : p.default_value(),
                      p.bounds(), p.unit().empty() ? "-" : p.unit(), p.doc()});
    }
    if (c.params_size() > 0) out += FormatTable(rows, {.indent = "  "});
    out += "\n";
  }
  std::fputs(out.c_str(), stdout);
  return 0;
}

absl::StatusOr<int> ShowPreset(Connection& connection, const std::string& name,
                               const std::string& controller) {
  PresetCatalog presets(connection);
  auto found = presets.Find(name);
  if (!found.ok()) return found.status();
  const v1::Preset& preset = **found;
  const v1::Scenario& s = preset.scenario();
  v1::SimulateRequest request;
  request.set_preset(preset.name());
  *request.mutable_scene() = s.scene();
  *request.mutable_faults() = s.faults();
  *request.mutable_reference() = s.reference();
  *request.mutable_options() = s.options();
  *request.mutable_controller() = s.controller();
  if (!controller.empty()) {
    if (auto status = CheckControllerName(controller); !status.ok()) return status;
    bool have = false;
    for (const v1::Controller& c : preset.controllers()) {
      if (ControllerName(c) == controller) {
        *request.mutable_controller() = c;
        have = true;
      }
    }
    if (!have) {
      return absl::InvalidArgumentError(
          absl::StrCat("preset '", name, "' has no tuning of controller '", controller, "'"));
    }
  }
  auto text = MessageToYamlText(
      request, absl::StrCat("armbench scenario: preset ", preset.name(), ", fully resolved\n",
                            preset.description(),
                            "\nRun it: armbench run --scenario THIS.yaml --out DIR"));
  if (!text.ok()) return text.status();
  std::fputs(text->c_str(), stdout);
  return 0;
}

absl::StatusOr<int> RunCommand(Connection& connection, const RequestSpec& spec,
                               const OutputOptions& output) {
  const auto start = Clock::now();
  PresetCatalog presets(connection);
  auto tree = BuildRequestTree(spec, PresetTrees(presets));
  if (!tree.ok()) return tree.status();
  auto request = ToSimulateRequest(*tree, TreeSource(spec));
  if (!request.ok()) return request.status();
  auto stream = Prepare(presets, *request, output, "run");
  if (!stream.ok()) return stream.status();
  auto runs = RunSimulate(connection, *request, *stream);
  if (!runs.ok()) return runs.status();
  const RunRecord& run = runs->front();
  const std::string summary_path = output.out_dir + "/summary.json";
  if (auto status = WriteRunSummary(summary_path, run, Since(start)); !status.ok()) return status;

  std::printf("%s\n\n%s", Describe(run).c_str(), FormatMetricsTable(*runs).c_str());
  std::printf("\nwrote %s (%lld rows), %s\n", run.csv_path.c_str(),
              static_cast<long long>(run.rows), summary_path.c_str());
  if (output.plots) {
    Figures(output.out_dir, run.header.scenario().preset().empty()
                                ? run.label
                                : absl::StrCat(run.header.scenario().preset(), ", ", run.label),
            *runs);
  }
  return 0;
}

absl::StatusOr<int> CompareCommand(Connection& connection, const RequestSpec& spec,
                                   const std::vector<std::string>& controllers,
                                   const OutputOptions& output) {
  const auto start = Clock::now();
  PresetCatalog presets(connection);
  auto tree = BuildRequestTree(spec, PresetTrees(presets));
  if (!tree.ok()) return tree.status();
  auto request = ToCompareRequest(*tree, controllers, TreeSource(spec));
  if (!request.ok()) return request.status();
  auto stream = Prepare(presets, *request, output, "compare");
  if (!stream.ok()) return stream.status();
  auto runs = RunCompare(connection, *request, *stream);
  if (!runs.ok()) return runs.status();
  const std::string summary_path = output.out_dir + "/summary.json";
  const std::string preset = runs->empty() ? request->preset()
                                           : runs->front().header.scenario().preset();
  if (auto status = WriteCompareSummary(summary_path, preset, *runs, Since(start)); !status.ok()) {
    return status;
  }
  std::printf("compare %s: %s (%.2f s wall)\n\n%s", preset.empty() ? "scenario" : preset.c_str(),
              absl::StrJoin(controllers, ", ").c_str(), Since(start),
              FormatMetricsTable(*runs).c_str());
  std::printf("\nwrote %s/{%s}/trajectory.csv, %s\n", output.out_dir.c_str(),
              absl::StrJoin(controllers, ",").c_str(), summary_path.c_str());
  if (output.plots) Figures(output.out_dir, preset.empty() ? "comparison" : preset, *runs);
  return 0;
}

absl::StatusOr<int> BenchCommand(Connection& connection, const std::string& suite_path,
                                 const std::string& junit_path, bool progress) {
  auto suite = LoadSuite(suite_path);
  if (!suite.ok()) return suite.status();
  std::printf("bench %s: %zu cases\n", suite->name.c_str(), suite->cases.size());
  std::vector<CaseResult> results;
  int checks = 0, passed = 0, errors = 0;
  PresetCatalog presets(connection);
  for (const SuiteCase& c : suite->cases) {
    const auto start = Clock::now();
    CaseResult result;
    result.name = c.name;
    RequestSpec spec;
    spec.scenario_tree = c.scenario;
    spec.preset = c.preset;
    spec.sets = c.sets;
    std::fflush(stdout);
    absl::StatusOr<std::vector<RunRecord>> runs = [&]() -> absl::StatusOr<std::vector<RunRecord>> {
      auto tree = BuildRequestTree(spec, PresetTrees(presets));
      if (!tree.ok()) return tree.status();
      auto request = ToCompareRequest(*tree, c.controllers, absl::StrCat(suite_path, " case ", c.name));
      if (!request.ok()) return request.status();
      request->set_summary_only(true);
      StreamOptions stream;
      stream.progress = progress && Progress::StderrIsTerminal();
      stream.progress_label = c.name;
      return RunCompare(connection, *request, stream);
    }();
    result.time_s = Since(start);
    std::printf("\n[%s] %s: %s  (%.1f s)\n", c.name.c_str(), c.preset.c_str(),
                absl::StrJoin(c.controllers, ", ").c_str(), result.time_s);
    if (!runs.ok()) {
      result.error = std::string(runs.status().message());
      std::printf("  ERROR %s\n", result.error.c_str());
      ++errors;
    } else {
      for (const RunRecord& run : *runs) {
        if (run.summary.reason() != v1::END_REASON_COMPLETED) {
          std::printf("  note  %s\n", Describe(run).c_str());
        }
      }
      for (const Expectation& e : c.expect) {
        for (CheckResult& r : Evaluate(e, *runs)) {
          ++checks;
          passed += r.passed ? 1 : 0;
          std::printf("  %s  %s   (%s)\n", r.passed ? "PASS" : "FAIL", r.text.c_str(),
                      r.measured.c_str());
          result.checks.push_back(std::move(r));
        }
      }
    }
    results.push_back(std::move(result));
  }
  const bool ok = passed == checks && errors == 0;
  std::printf("\n%s %s: %d of %d checks passed%s\n", ok ? "PASS" : "FAIL", suite->name.c_str(),
              passed, checks, errors ? absl::StrCat(", ", errors, " cases did not run").c_str() : "");
  if (!junit_path.empty()) {
    const auto dir = std::filesystem::path(junit_path).parent_path();
    std::error_code ec;
    if (!dir.empty()) std::filesystem::create_directories(dir, ec);
    std::ofstream out(junit_path, std::ios::trunc);
    out << JUnitXml(suite->name, results);
    if (!out) return absl::PermissionDeniedError(absl::StrCat(junit_path, ": cannot write"));
    std::printf("junit: %s\n", junit_path.c_str());
  }
  return ok ? 0 : 1;
}

}  // namespace armbench::client
