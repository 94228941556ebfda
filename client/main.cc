// armbench: run and compare fault-tolerant controllers on the armbench server (remote with
// --server host:port, else in-process), write CSV/JSON/figures, and check benchmark suites.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "client/commands.h"
#include "client/connection.h"

namespace {

using armbench::client::Connection;

int Fail(const std::string& message, int code = 1) {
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

int Main(int argc, char** argv) {
  CLI::App app{"armbench: benchmark robust adaptive fault-tolerant controllers on faulty robot "
               "arms (Zhou, Huang & Song)"};
  app.require_subcommand(1);
  app.fallthrough();
  std::string server;
  double connect_timeout_s = 5.0;
  app.add_option("--server", server,
                 "armbench server host:port (default: start an in-process server)");
  app.add_option("--connect-timeout", connect_timeout_s, "seconds to wait for --server")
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
    cmd->add_option("--preset", spec.preset, "preset to start from (armbench list presets)");
    cmd->add_option("--scenario", spec.scenario_file,
                    "scenario file: the request in YAML (see armbench show-preset)")
        ->check(CLI::ExistingFile);
    cmd->add_option("--set", spec.sets,
                    "override any request field, PATH=VALUE (e.g. controller.proposed.k=50, "
                    "options.duration=5); repeatable")
        ->allow_extra_args(false);
    cmd->add_option("--out", output.out_dir, "output directory")->required();
    cmd->add_option("--sample-rate", output.sample_rate_hz,
                    "record samples at about this rate [Hz] (sets options.decimation from dt, "
                    "unless the request sets it; default: the preset's decimation)")
        ->check(kPositive);
    cmd->add_flag("--no-plots", no_plots, "do not draw figures");
    cmd->add_flag("--no-progress", no_progress, "no progress bar");
  };

  auto* list = app.add_subcommand("list", "list presets or controllers");
  std::string what, list_preset;
  list->add_option("what", what, "presets | controllers")
      ->check(CLI::IsMember({"presets", "controllers"}));
  list->add_option("--preset", list_preset, "controllers: report this preset's tuning");

  auto* show = app.add_subcommand("show-preset", "print a preset's resolved request as YAML");
  std::string show_name, show_controller;
  show->add_option("preset", show_name, "preset name")->required();
  show->add_option("--controller", show_controller, "show this controller's tuning");

  auto* run = app.add_subcommand("run", "one run: trajectory.csv, summary.json, figures");
  add_request_options(run);
  run->add_option("--controller", spec.controller, "controller (default: the preset's)");

  auto* compare = app.add_subcommand("compare", "several controllers on one scenario, concurrently");
  add_request_options(compare);
  std::vector<std::string> controllers;
  compare->add_option("--controllers", controllers, "controllers, comma separated")
      ->required()
      ->delimiter(',');

  auto* bench = app.add_subcommand("bench", "run a suite of cases and check its expectations");
  std::string suite, junit;
  bench->add_option("suite", suite, "suite file (YAML)")->required()->check(CLI::ExistingFile);
  bench->add_option("--junit", junit, "write JUnit XML here");
  bench->add_flag("--no-progress", no_progress, "no progress bar");

  // An unknown command is named as such (CLI11 would only say that one is required).
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--server" || arg == "--connect-timeout" || arg == "--tls-ca" ||
        arg == "--tls-cert" || arg == "--tls-key") {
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
                      "' (commands: list, show-preset, run, compare, bench; see armbench --help)",
                  2);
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
    return Fail(std::string(e.what()) + " (see armbench --help)", 2);
  }
  if (*list && what.empty()) return Fail("list: what to list? presets or controllers", 2);
  output.plots = !no_plots;
  output.progress = !no_progress;

  auto connection = Connection::Open(
      server, std::chrono::milliseconds(static_cast<long long>(connect_timeout_s * 1000)), tls);
  if (!connection.ok()) {
    return Fail(std::string(connection.status().message()),
                armbench::client::ExitCodeFor(connection.status().code()));
  }
  Connection& c = **connection;

  absl::StatusOr<int> result = 1;
  if (*list) {
    result = what == "presets" ? armbench::client::ListPresets(c)
                               : armbench::client::ListControllers(c, list_preset);
  } else if (*show) {
    result = armbench::client::ShowPreset(c, show_name, show_controller);
  } else if (*run) {
    result = armbench::client::RunCommand(c, spec, output);
  } else if (*compare) {
    result = armbench::client::CompareCommand(c, spec, controllers, output);
  } else if (*bench) {
    result = armbench::client::BenchCommand(c, suite, junit, output.progress);
  }
  std::fflush(stdout);
  if (!result.ok()) {
    return Fail(std::string(result.status().message()),
                armbench::client::ExitCodeFor(result.status().code()));
  }
  return *result;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Main(argc, argv);
  } catch (const std::exception& e) {
    return Fail(std::string("internal error: ") + e.what());
  } catch (...) {
    return Fail("internal error");
  }
}
