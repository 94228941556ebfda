#include "server/dashboard_listener.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "server/listen_address.h"
#include "server/tls.h"
#include "spdlog/spdlog.h"

namespace armbench::server {

absl::StatusOr<std::unique_ptr<DashboardListener>> DashboardListener::Start(
    const ServerOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  auto address = ParseListenAddress(options.http);
  if (!address.ok()) {
    return base::Check::Invalid(base::FieldPath().Field("--http"),
                                std::string(address.status().message()));
  }
  if (options.store.empty()) {
    return base::Check::Invalid(base::FieldPath().Field("--http"),
                                "needs --store (the dashboard shows the results store)");
  }
  auto opened = store::Store::Open(options.store);
  if (!opened.ok()) return opened.status();
  std::unique_ptr<DashboardListener> listener(new DashboardListener());
  listener->store_ = *std::move(opened);
  dashboard::HttpOptions http;
  // cpp-httplib takes a bracketed IPv6 host without its brackets.
  http.host = address->host.starts_with('[') ? address->host.substr(1, address->host.size() - 2)
                                             : address->host;
  http.port = address->port;
  http.tls_cert = options.tls.cert;
  http.tls_key = options.tls.key;
  http.tls_client_ca = options.tls.client_ca;
  // The gRPC listener's bounds: a request must arrive within --handshake-timeout, be at most
  // --max-request-bytes; the HTTP server's own: its idle keep-alive and concurrent requests.
  http.read_timeout_s = static_cast<int>(std::ceil(options.handshake_timeout));
  http.max_request_bytes = static_cast<std::size_t>(options.max_request_bytes);
  http.idle_timeout_s = static_cast<int>(std::ceil(options.http_idle_timeout));
  http.max_concurrent = options.http_max_requests;
  auto server = dashboard::HttpServer::Start(*listener->store_, http);
  if (!server.ok()) {
    return absl::Status(server.status().code(),
                        absl::StrCat("--http ", options.http, ": ", server.status().message()));
  }
  listener->http_ = *std::move(server);
  if (!options.tls.enabled() && !IsLoopbackOnly(options.http)) {
    spdlog::warn("dashboard on {} without TLS: anyone who can reach it can read every stored "
                 "run in plaintext (use --tls-cert/--tls-key, and --tls-client-ca to admit only "
                 "clients with a certificate)",
                 options.http);
  }
  return listener;
}

DashboardListener::~DashboardListener() {
  if (http_) http_->Stop();
}

}  // namespace armbench::server
