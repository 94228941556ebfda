#include "client/connection_flags.h"

#include <chrono>
#include <cmath>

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
}

absl::StatusOr<std::unique_ptr<Connection>> ConnectionFlags::Open() const {
  auto connection = Connection::Open(
      server_, std::chrono::milliseconds(static_cast<long long>(connect_timeout_s_ * 1000)), tls_);
  if (!connection.ok()) return connection.status();
  (*connection)
      ->set_idle_timeout(std::chrono::milliseconds(
          static_cast<long long>(std::ceil(idle_timeout_s_ * 1000))));
  return connection;
}

}  // namespace armbench::client
