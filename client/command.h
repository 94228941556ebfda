#pragma once
// One subcommand of `armbench`: it declares its flags on the CLI11 app, checks what CLI11 cannot
// once they are parsed, and runs over a connection. main() (client/main.cc) adds each command,
// parses the command line and dispatches to the one given; a command says how it ended (an
// Ending) or why it failed (a status), and main alone turns that into the exit status
// (client/exit_code.h).

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/connection.h"
#include "client/exit_code.h"

namespace armbench::client {

class Command {
 public:
  virtual ~Command() = default;
  Command(const Command&) = delete;
  Command& operator=(const Command&) = delete;

  /// Whether the command line gave this command (once parsed).
  bool Given() const { return static_cast<bool>(*app_); }
  /// Once parsed: a usage error CLI11 does not find itself (main prints it and exits kExitUsage,
  /// before it connects). OK by default.
  virtual absl::Status CheckUsage() { return absl::OkStatus(); }
  /// Runs the command over `connection`: how it ended, or why it failed.
  virtual absl::StatusOr<Ending> Run(Connection& connection) = 0;

 protected:
  /// `app`: the command's own subcommand of the armbench app.
  explicit Command(CLI::App* app) : app_(app) {}

 private:
  CLI::App* app_;
};

/// A finite number > 0. CLI11 prefixes the option's name: "--sample-rate: must be a number > 0,
/// got 0" (its PositiveNumber would print the range up to DBL_MAX in full).
const CLI::Validator& PositiveNumber();

/// The message for a command line whose command is none of `app`'s subcommands ("unknown
/// command 'X' (commands: list, ...; see armbench --help)"), where CLI11 would only say that one
/// is required; nullopt when it names one of them, or none.
std::optional<std::string> UnknownCommand(const CLI::App& app, int argc, char** argv);

}  // namespace armbench::client
