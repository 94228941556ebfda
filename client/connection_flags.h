#pragma once
// armbench's global flags: which server (--server, else an in-process one), how long to wait for
// it and for a silent stream, TLS towards it, the in-process server's results store (--store,
// --no-store) and the tags of every run (--tag).

#include <CLI/CLI.hpp>

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/connection.h"

namespace armbench::client {

class ConnectionFlags {
 public:
  /// Declares --server, --connect-timeout, --idle-timeout, --tls-ca, --tls-cert, --tls-key,
  /// --store, --no-store, --store-samples, --tag.
  void Add(CLI::App& app);
  /// Once parsed: --store or --no-store with --server, a --tag that is not KEY=VALUE.
  absl::Status CheckUsage() const;
  /// The connection they name, with its idle timeout and the runs' context (the tags and
  /// `command_line`).
  absl::StatusOr<std::unique_ptr<Connection>> Open(const std::string& command_line = "") const;

 private:
  std::string server_;
  std::string store_;
  bool no_store_{false};
  bool store_samples_{false};
  std::vector<std::string> tags_;
  double connect_timeout_s_{5.0};
  double idle_timeout_s_{std::chrono::duration<double>(kDefaultIdleTimeout).count()};
  ClientTls tls_;
};

/// The in-process server's default store: $XDG_DATA_HOME/armbench/results.db, else
/// $HOME/.local/share/armbench/results.db (the directory is created); FAILED_PRECONDITION when
/// neither variable is set.
absl::StatusOr<std::string> DefaultStorePath();

/// argv as one shell-quoted line ("armbench run --set 'options.duration=2'").
std::string CommandLineOf(int argc, char** argv);

}  // namespace armbench::client
