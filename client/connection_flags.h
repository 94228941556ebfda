#pragma once
// armbench's global flags: which server (--server, else an in-process one), how long to wait for
// it and for a silent stream, and TLS towards it.

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "client/connection.h"

namespace armbench::client {

class ConnectionFlags {
 public:
  /// Declares --server, --connect-timeout, --idle-timeout, --tls-ca, --tls-cert, --tls-key.
  void Add(CLI::App& app);
  /// The connection they name, with its idle timeout.
  absl::StatusOr<std::unique_ptr<Connection>> Open() const;

 private:
  std::string server_;
  double connect_timeout_s_{5.0};
  double idle_timeout_s_{std::chrono::duration<double>(kDefaultIdleTimeout).count()};
  ClientTls tls_;
};

}  // namespace armbench::client
