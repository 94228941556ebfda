#pragma once
// The web dashboard's listener (armbench-server --http, armbench dashboard): the address checked
// as --listen is, the same warning as the gRPC listener's on a non-loopback address without TLS,
// the store opened (read by the dashboard only), and the HTTP server started with the bounds of
// ServerOptions (dashboard/http_server.h).

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "dashboard/http_server.h"
#include "server/options.h"
#include "store/store.h"

namespace armbench::server {

class DashboardListener {
 public:
  /// Serves the store options.store on options.http, HTTPS with options.tls. INVALID_ARGUMENT
  /// naming --http for a bad address or a missing --store; the store's refusal; UNAVAILABLE when
  /// the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<DashboardListener>> Start(const ServerOptions& options);
  ~DashboardListener();

  /// "http://127.0.0.1:8080/".
  std::string url() const { return http_->url(); }
  int port() const { return http_->port(); }

 private:
  DashboardListener() = default;
  std::unique_ptr<store::Store> store_;
  std::unique_ptr<dashboard::HttpServer> http_;  // stopped before the store closes
};

}  // namespace armbench::server
