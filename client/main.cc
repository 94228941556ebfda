// armbench: run and compare fault-tolerant controllers on the armbench server (remote with
// --server host:port, else in-process), write CSV/JSON/figures, and check benchmark suites.
// This file only dispatches: each command is its own file (client/*_command.h), and how a
// command ends becomes the exit status here alone (client/exit_code.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "client/bench_command.h"
#include "client/command.h"
#include "client/compare_command.h"
#include "client/connection_flags.h"
#include "client/dashboard_command.h"
#include "client/exit_code.h"
#include "client/history_command.h"
#include "client/interrupt.h"
#include "client/list_command.h"
#include "client/run_command.h"
#include "client/show_command.h"
#include "client/show_run_command.h"
#include "client/stability_command.h"
#include "client/study_command.h"
#include "store/build_info.h"

namespace armbench::client {
namespace {

int UsageError(const std::string& message) {
  std::fprintf(stderr, "armbench: %s\n", message.c_str());
  return kExitUsage;
}

// Every command, in the order --help lists them.
std::vector<std::unique_ptr<Command>> AddCommands(CLI::App& app) {
  std::vector<std::unique_ptr<Command>> commands;
  commands.push_back(AddListCommand(app));
  commands.push_back(AddShowCommand(app));
  commands.push_back(AddRunCommand(app));
  commands.push_back(AddCompareCommand(app));
  commands.push_back(AddStabilityCommand(app));
  commands.push_back(AddBenchCommand(app));
  commands.push_back(AddStudyCommand(app));
  commands.push_back(AddHistoryCommand(app));
  commands.push_back(AddShowRunCommand(app));
  commands.push_back(AddDashboardCommand(app));
  return commands;
}

absl::StatusOr<int> Main(int argc, char** argv) {
  CLI::App app{"armbench: benchmark robust adaptive fault-tolerant controllers on faulty robot "
               "arms (Zhou, Huang & Song)"};
  app.require_subcommand(1);
  app.fallthrough();
  app.set_version_flag("--version", store::VersionText());
  ConnectionFlags connection_flags;
  connection_flags.Add(app);
  const std::vector<std::unique_ptr<Command>> commands = AddCommands(app);
  if (const auto unknown = UnknownCommand(app, argc, argv)) return UsageError(*unknown);
  try {
    app.parse(argc, argv);  // CLI11 reports help, version and parse errors by throwing
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return UsageError(std::string(e.what()) + " (see armbench --help)");
  }
  for (const std::unique_ptr<Command>& command : commands) {
    if (!command->Given()) continue;
    for (absl::Status usage : {connection_flags.CheckUsage(), command->CheckUsage()}) {
      if (!usage.ok()) return UsageError(std::string(usage.message()));
    }
    auto connection = connection_flags.Open(CommandLineOf(argc, argv));
    if (!connection.ok()) return connection.status();
    absl::StatusOr<Ending> ending = command->Run(**connection);
    if (!ending.ok()) return ending.status();
    return ExitCodeOf(*ending);
  }
  return absl::InternalError("no command ran");  // require_subcommand(1) makes one
}

}  // namespace
}  // namespace armbench::client

int main(int argc, char** argv) {
  armbench::client::InstallInterruptWatcher();  // before any thread starts
  // The one exit policy (client/exit_code.h): a failure's message on stderr, its status code's
  // exit status; an exception is an internal error.
  return armbench::client::Conclude([&] { return armbench::client::Main(argc, argv); });
}
