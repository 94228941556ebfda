// armbench: run and compare fault-tolerant controllers on the armbench server (remote with
// --server host:port, else in-process), write CSV/JSON/figures, and check benchmark suites.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_split.h"
#include "client/commands.h"
#include "client/connection.h"
#include "client/exit_code.h"
#include "client/interrupt.h"
#include "client/plots.h"
#include "client/study_command.h"
#include "client/suite.h"

namespace {

using armbench::client::Connection;

using armbench::client::kExitUsage;

int Fail(const std::string& message, int code) {
  std::fprintf(stderr, "armbench: %s\n", message.c_str());
  return code;
}

// A finite number > 0. CLI11 prefixes the option's name: "--sample-rate: must be a number > 0,
// got 0" (its PositiveNumber would print the range up to DBL_MAX in full).
const CLI::Validator kPositive(
    [](std::string& text) -> std::string {
      char* end = nullptr;
      const double value = std::strtod(text.c_str(), &end);
      if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(value) ||
          !(value > 0)) {
        return "must be a number > 0, got " + text;
      }
      return "";
    },
    "NUMBER > 0");

absl::StatusOr<int> Main(int argc, char** argv) {
  CLI::App app{"armbench: benchmark robust adaptive fault-tolerant controllers on faulty robot "
               "arms (Zhou, Huang & Song)"};
  app.require_subcommand(1);
  app.fallthrough();
  app.set_version_flag("--version", std::string("armbench ") + ARMBENCH_VERSION);
  std::string server;
  double connect_timeout_s = 5.0;
  app.add_option("--server", server,
                 "armbench server host:port, or replicas a:p1,b:p2 (IP addresses) or one DNS "
                 "name resolving to several; calls spread over them round_robin (default: start "
                 "an in-process server)");
  app.add_option("--connect-timeout", connect_timeout_s, "seconds to wait for --server")
      ->check(kPositive);
  double idle_timeout_s =
      std::chrono::duration<double>(armbench::client::kDefaultIdleTimeout).count();
  app.add_option("--idle-timeout", idle_timeout_s,
                 "seconds a run's stream may send nothing before the call is given up (60; a "
                 "summary-only run, as bench's, is silent while it computes and not bounded)")
      ->check(kPositive);
  armbench::client::ClientTls tls;
  app.add_option("--tls-ca", tls.ca,
                 "talk TLS to --server, trusting the CA in this PEM file (default: plaintext)")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-cert", tls.cert,
                 "mutual TLS: present this client certificate (PEM) to --server; needs --tls-key")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-key", tls.key, "the private key of --tls-cert (PEM)")
      ->check(CLI::ExistingFile);

  armbench::client::RequestSpec spec;
  armbench::client::OutputOptions output;
  bool no_plots = false, no_progress = false;
  const auto add_request_options = [&](CLI::App* cmd) {
    cmd->add_option("--preset", spec.preset,
                    "preset to run (armbench list presets); give this or --scenario");
    cmd->add_option("--scenario", spec.scenario_file,
                    "scenario file: the request in YAML, naming its own preset or none (see "
                    "armbench show-preset); give this or --preset")
        ->check(CLI::ExistingFile);
    cmd->add_option("--set", spec.sets,
                    "override any request field, PATH=VALUE (e.g. controller.proposed.k=50, "
                    "options.duration=5); repeatable")
        ->allow_extra_args(false);
    cmd->add_option("--out", output.out_dir,
                    "output directory; what its manifest.json lists (a previous run) is removed")
        ->required();
    cmd->add_option("--sample-rate", output.sample_rate_hz,
                    "record samples at about this rate [Hz] (sets options.decimation from dt; "
                    "an error when the file or --set also sets it; default: the preset's "
                    "decimation)")
        ->check(kPositive);
    cmd->add_flag("--no-plots", no_plots, "do not draw figures");
    cmd->add_flag("--no-progress", no_progress, "no progress bar");
  };

  auto* list = app.add_subcommand("list", "list presets, controllers or bundled arm models");
  std::string what, list_preset;
  list->add_option("what", what, "presets | controllers | models")
      ->check(CLI::IsMember({"presets", "controllers", "models"}));
  list->add_option("--preset", list_preset, "controllers: report this preset's tuning");

  auto* show = app.add_subcommand("show-preset", "print a preset's resolved request as YAML");
  std::string show_name, show_controller;
  armbench::client::ShowOptions show_options;
  show->add_option("preset", show_name, "preset name")->required();
  show->add_option("--controller", show_controller, "show this controller's tuning");
  show->add_flag("--standalone", show_options.standalone,
                 "a scenario without the preset: no preset fallback, no clear_* flags, no "
                 "options.decimation (a deleted list is empty)");
  show->add_option("--sample-rate", show_options.sample_rate_hz,
                   "write options.decimation for this sample rate [Hz]")
      ->check(kPositive);

  auto* run = app.add_subcommand("run", "one run: trajectory.csv, summary.json, figures");
  add_request_options(run);
  run->add_option("--controller", spec.controller, "controller (default: the preset's)");

  // The figures' formats (run, compare, stability and study).
  std::string formats = "png,svg";
  const auto add_formats = [&](CLI::App* cmd) {
    cmd->add_option("--formats", formats, "figure formats, comma separated: png, svg")
        ->capture_default_str();
  };
  add_formats(run);

  auto* compare = app.add_subcommand("compare", "several controllers on one scenario, concurrently");
  add_request_options(compare);
  add_formats(compare);
  std::vector<std::string> controllers;
  compare->add_option("--controllers", controllers,
                      "controllers, comma separated; NAME:PARAM=VALUE[:...] for a variant "
                      "(labelled by the entry, e.g. proposed:k=50; a repeated entry gets #2)")
      ->required()
      ->delimiter(',');

  auto* stability = app.add_subcommand(
      "stability", "the step-size study: the largest dt and control period per controller");
  add_request_options(stability);
  add_formats(stability);
  stability->add_option("--controllers", controllers, "controllers, comma separated")
      ->required()
      ->delimiter(',');
  armbench::client::StabilitySettings stability_settings;
  stability->add_option("--dt-low", stability_settings.dt_low, "reference dt, the bracket's low end [s] (1e-5)")
      ->check(kPositive);
  stability->add_option("--dt-high", stability_settings.dt_high, "the dt bracket's top [s] (1e-3)")
      ->check(kPositive);
  stability->add_option("--period-low", stability_settings.period_low,
                        "reference control period [s] (default: options.dt)")
      ->check(kPositive);
  stability->add_option("--period-high", stability_settings.period_high,
                        "the control-period bracket's top [s] (100·dt)")
      ->check(kPositive);
  stability->add_flag("--no-control-period", stability_settings.skip_control_period,
                      "skip the control-period study");
  stability->add_option("--metric", stability_settings.metric, "metric compared (max_abs_e_tail)");
  stability->add_option("--tolerance", stability_settings.tolerance,
                        "allowed |metric - reference| in the metric's unit (1e-3)")
      ->check(kPositive);
  stability->add_option("--resolution", stability_settings.resolution,
                        "bisect until high/low <= 1 + this (0.1)")
      ->check(kPositive);

  auto* bench = app.add_subcommand("bench", "run a suite of cases and check its expectations");
  armbench::client::BenchOptions bench_options;
  std::string tolerance = "5%";
  bench->add_option("suite", bench_options.suite_path, "suite file (YAML)")
      ->required()
      ->check(CLI::ExistingFile);
  bench->add_option("--junit", bench_options.junit_path, "write JUnit XML here");
  bench->add_option("--case", bench_options.case_name, "run only this case");
  bench->add_option("--out", bench_options.out_dir,
                    "write DIR/summary.json (a baseline for later runs) and keep the "
                    "trajectories of failing cases under DIR/<case>/");
  bench->add_option("--baseline", bench_options.baseline_path,
                    "the summary.json of an earlier --out: every lower-is-better metric must "
                    "stay within --tolerance of it")
      ->check(CLI::ExistingFile);
  bench->add_option("--tolerance", tolerance, "allowed regression against --baseline (5% or 0.05)")
      ->capture_default_str();
  bench->add_flag("--no-progress", no_progress, "no progress bar");

  auto* study = app.add_subcommand(
      "study", "a grid / Monte Carlo study: results.csv, summary.json, figures; resumable");
  std::string study_spec;
  armbench::client::StudyOptions study_options;
  std::string plot_metrics;
  study->add_option("spec", study_spec, "study file (YAML; see studies/)")
      ->required()
      ->check(CLI::ExistingFile);
  study->add_option("--out", study_options.out_dir,
                    "output directory (rerunning into it skips the runs it holds)")
      ->required();
  std::vector<std::string> study_sets;
  study->add_option("--set", study_sets,
                    "override a field of the study file, PATH=VALUE (base.options.duration=1, "
                    "monte_carlo.samples=10, axes.0.values=[1,2]); repeatable")
      ->allow_extra_args(false);
  study->add_option("--parallel", study_options.parallel,
                    "Sweep calls in flight (default: 4 per replica of --server, or 2 per core "
                    "in-process: a worker's next point waits queued while its last one ends)")
      ->check(CLI::PositiveNumber);
  study->add_option("--runs-per-call", study_options.runs_per_call, "runs per Sweep call")
      ->check(CLI::PositiveNumber);
  study->add_option("--plot-metrics", plot_metrics,
                    "metrics to draw, comma separated (default: every metric)");
  std::string study_formats = "png";  // a study draws dozens of figures: PNG unless asked
  study->add_option("--formats", study_formats, "figure formats, comma separated: png, svg")
      ->capture_default_str();
  study->add_flag("--plan", study_options.plan_only,
                  "only write DIR/plan.jsonl (the runs, for a client that executes them itself)");
  study->add_flag("--no-plots", no_plots, "do not draw figures");
  study->add_flag("--no-progress", no_progress, "no progress bar");

  // An unknown command is named as such (CLI11 would only say that one is required).
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--server" || arg == "--connect-timeout" || arg == "--idle-timeout" ||
        arg == "--tls-ca" || arg == "--tls-cert" || arg == "--tls-key") {
      ++i;
      continue;
    }
    if (arg.empty() || arg[0] == '-') continue;
    bool known = false;
    for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known = known || sub->check_name(arg);
    }
    if (!known) {
      return Fail("unknown command '" + arg +
                      "' (commands: list, show-preset, run, compare, stability, study, bench; "
                      "see armbench --help)",
                  kExitUsage);
    }
    break;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return Fail(std::string(e.what()) + " (see armbench --help)", kExitUsage);
  }
  if (*list && what.empty()) {
    return Fail("list: what to list? presets, controllers or models", kExitUsage);
  }
  output.plots = !no_plots;
  if (auto parsed = armbench::client::ParseFigureFormats(formats, "--formats"); parsed.ok()) {
    output.formats = *std::move(parsed);
  } else {
    return Fail(std::string(parsed.status().message()), kExitUsage);
  }
  output.progress = !no_progress;

  auto connection = Connection::Open(
      server, std::chrono::milliseconds(static_cast<long long>(connect_timeout_s * 1000)), tls);
  if (!connection.ok()) return connection.status();
  Connection& c = **connection;
  c.set_idle_timeout(
      std::chrono::milliseconds(static_cast<long long>(std::ceil(idle_timeout_s * 1000))));

  absl::StatusOr<int> result = absl::InternalError("no command ran");
  if (*list) {
    if (what == "presets") result = armbench::client::ListPresets(c);
    else if (what == "models") result = armbench::client::ListModels(c);
    else result = armbench::client::ListControllers(c, list_preset);
  } else if (*show) {
    result = armbench::client::ShowPreset(c, show_name, show_controller, show_options);
  } else if (*run) {
    result = armbench::client::RunCommand(c, spec, output);
  } else if (*compare) {
    result = armbench::client::CompareCommand(c, spec, controllers, output);
  } else if (*study) {
    study_options.plots = !no_plots;
    study_options.progress = !no_progress;
    for (absl::string_view m : absl::StrSplit(plot_metrics, ',', absl::SkipEmpty())) {
      study_options.plot_metrics.emplace_back(m);
    }
    auto parsed = armbench::client::ParseFigureFormats(study_formats, "--formats");
    if (!parsed.ok()) return Fail(std::string(parsed.status().message()), kExitUsage);
    study_options.formats = *std::move(parsed);
    result = armbench::client::StudyCommand(c, study_spec, study_sets, study_options);
  } else if (*stability) {
    result = armbench::client::StabilityCommand(c, spec, controllers, stability_settings, output);
  } else if (*bench) {
    auto parsed = armbench::client::ParseTolerance(tolerance);
    if (!parsed.ok()) return Fail(std::string(parsed.status().message()), kExitUsage);
    bench_options.tolerance = *parsed;
    bench_options.progress = output.progress;
    result = armbench::client::BenchCommand(c, bench_options);
  }
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  armbench::client::InstallInterruptWatcher();  // before any thread starts
  // The one exit policy (client/exit_code.h): a failure's message on stderr, its status code's
  // exit status; an exception is an internal error.
  return armbench::client::Conclude([&] { return Main(argc, argv); });
}
