#include "client/connection_flags.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"

#include "client/command.h"

namespace armbench::client {

void ConnectionFlags::Add(CLI::App& app) {
  app.add_option("--server", server_,
                 "armbench server host:port, or replicas a:p1,b:p2 (IP addresses) or one DNS "
                 "name resolving to several; calls spread over them round_robin (default: start "
                 "an in-process server)");
  app.add_option("--connect-timeout", connect_timeout_s_, "seconds to wait for --server")
      ->check(PositiveNumber());
  app.add_option("--idle-timeout", idle_timeout_s_,
                 "seconds a run's stream may send nothing before the call is given up (60; a "
                 "summary-only run, as bench's, is silent while it computes and not bounded)")
      ->check(PositiveNumber());
  app.add_option("--tls-ca", tls_.ca,
                 "talk TLS to --server, trusting the CA in this PEM file (default: plaintext)")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-cert", tls_.cert,
                 "mutual TLS: present this client certificate (PEM) to --server; needs --tls-key")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-key", tls_.key, "the private key of --tls-cert (PEM)")
      ->check(CLI::ExistingFile);
  app.add_option("--store", store_,
                 "the in-process server keeps every run in this SQLite file (default: "
                 "$XDG_DATA_HOME/armbench/results.db, ~/.local/share/... without it)");
  app.add_flag("--no-store", no_store_, "the in-process server keeps no run")
      ->excludes(app.get_option("--store"));
  app.add_flag("--store-samples", store_samples_,
               "the in-process server keeps every run's samples in the store too (compressed), "
               "for the plots of armbench dashboard")
      ->excludes(app.get_option("--no-store"));
  app.add_option("--tag", tags_,
                 "KEY=VALUE kept with every run this command asks for (repeatable: --tag "
                 "branch=main --tag commit=abc123); ListRuns and history filter on them");
}

absl::Status ConnectionFlags::CheckUsage() const {
  if (!server_.empty() && (no_store_ || !store_.empty() || store_samples_)) {
    return absl::InvalidArgumentError(
        "--store, --no-store and --store-samples choose the in-process server's store; with "
        "--server the server's own --store keeps the runs");
  }
  for (const std::string& tag : tags_) {
    const auto equals = tag.find('=');
    if (equals == std::string::npos || equals == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("--tag: must be KEY=VALUE, got '", tag, "'"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> DefaultStorePath() {
  std::filesystem::path dir;
  if (const char* data = std::getenv("XDG_DATA_HOME"); data != nullptr && *data != '\0') {
    dir = data;
  } else if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    dir = std::filesystem::path(home) / ".local" / "share";
  } else {
    return absl::FailedPreconditionError(
        "no place for the results store: set XDG_DATA_HOME or HOME, or pass --store PATH or "
        "--no-store");
  }
  dir /= "armbench";
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    return absl::FailedPreconditionError(absl::StrCat(
        "cannot create the results store's directory ", dir.string(), ": ", error.message(),
        " (pass --store PATH or --no-store)"));
  }
  return (dir / "results.db").string();
}

std::string CommandLineOf(int argc, char** argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) {
    std::string arg = argv[i];
    const bool plain = !arg.empty() && arg.find_first_not_of(
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-./=:,+@%") ==
        std::string::npos;
    if (!plain) arg = absl::StrCat("'", absl::StrReplaceAll(arg, {{"'", "'\\''"}}), "'");
    absl::StrAppend(&line, i == 0 ? "" : " ", arg);
  }
  return line;
}

absl::StatusOr<std::unique_ptr<Connection>> ConnectionFlags::Open(
    const std::string& command_line) const {
  std::string store = store_;
  if (server_.empty() && !no_store_ && store.empty()) {
    auto path = DefaultStorePath();
    if (!path.ok()) return path.status();
    store = *std::move(path);
  }
  auto connection = Connection::Open(
      server_, std::chrono::milliseconds(static_cast<long long>(connect_timeout_s_ * 1000)), tls_,
      server_.empty() && !no_store_ ? store : "", store_samples_);
  if (!connection.ok()) return connection.status();
  v1::RunContext context;
  // The server keeps at most 4096 bytes of it (store/run_queries.h): a longer line is cut there,
  // at a character's start, and says so.
  constexpr std::size_t kMostBytes = 4096;
  const std::string kCut = " …";
  std::string line = command_line;
  if (line.size() > kMostBytes) {
    std::size_t end = kMostBytes - kCut.size();
    while (end > 0 && (static_cast<unsigned char>(line[end]) & 0xC0) == 0x80) --end;
    line = absl::StrCat(line.substr(0, end), kCut);
  }
  context.set_command_line(line);
  for (const std::string& tag : tags_) {
    const auto equals = tag.find('=');
    (*context.mutable_tags())[tag.substr(0, equals)] = tag.substr(equals + 1);
  }
  (*connection)->set_run_context(std::move(context));
  (*connection)
      ->set_idle_timeout(std::chrono::milliseconds(
          static_cast<long long>(std::ceil(idle_timeout_s_ * 1000))));
  return connection;
}

}  // namespace armbench::client
