#pragma once
// `armbench dashboard`'s web server: the server library's dashboard listener
// (server/dashboard_listener.h) over the CLI's own results store, with the server's default
// bounds. Like the in-process gRPC server, the one way the CLI reaches into server/.

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace armbench::client {

struct DashboardFiles {
  std::string cert;       ///< PEM: serve HTTPS with it (and `key`)
  std::string key;
  std::string client_ca;  ///< PEM: require a client certificate it signed
};

class InProcessDashboard {
 public:
  virtual ~InProcessDashboard() = default;
  /// "http://127.0.0.1:8080/".
  virtual std::string url() const = 0;
};

/// Serves the store `store` (an SQLite file) on `http` (host:port; port 0: the system picks).
/// Warns, as armbench-server does, on a non-loopback address without TLS.
absl::StatusOr<std::unique_ptr<InProcessDashboard>> StartInProcessDashboard(
    const std::string& http, const std::string& store, const DashboardFiles& tls);

}  // namespace armbench::client
