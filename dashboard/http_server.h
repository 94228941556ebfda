#pragma once
// The dashboard's web server (cpp-httplib): the site's pages (dashboard/site/, embedded at build
// time), Chart.js from Debian's libjs-chart.js, and the JSON API (dashboard/api.h) under /api/.
// Read-only: GET only. HTTPS with a certificate and key (and, with a client CA, mutual TLS).
//
// Bounds, as the gRPC listener has them: a request's header and body must arrive within the
// read timeout, a keep-alive connection without a request for the idle timeout is closed, a
// request body beyond max_request_bytes is refused (413; headers and the URI are bounded by
// cpp-httplib at 8 KiB each), and at most max_concurrent requests are served at once (one
// thread each; further connections wait in the listen backlog, never in an unbounded queue).

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "store/store.h"

namespace armbench::dashboard {

/// Where Debian's libjs-chart.js puts Chart.js (UMD build).
inline constexpr char kDebianChartJs[] = "/usr/share/javascript/chart.js/chart.min.js";

struct HttpOptions {
  std::string host{"127.0.0.1"};  ///< checked by the caller (server/listen_address.h)
  int port{8080};                 ///< 0: the system picks one
  std::string tls_cert;           ///< PEM; with tls_key: HTTPS
  std::string tls_key;
  std::string tls_client_ca;      ///< PEM; set: clients must present a certificate it signed
  int read_timeout_s{10};         ///< [s] for a request to arrive, ≥ 1
  int idle_timeout_s{5};          ///< [s] a keep-alive connection may wait for its next request, ≥ 1
  std::size_t max_request_bytes{64 << 10};  ///< request body, ≥ 1
  int max_concurrent{8};          ///< requests served at once, ≥ 1
  std::string chart_js{kDebianChartJs};
};

class HttpServer {
 public:
  /// Serves `store` (which outlives the server) on options.host:options.port, from a thread of
  /// its own. UNAVAILABLE when it cannot listen; FAILED_PRECONDITION naming the file when
  /// Chart.js or a TLS file cannot be read; INVALID_ARGUMENT naming a bound.
  static absl::StatusOr<std::unique_ptr<HttpServer>> Start(store::Store& store,
                                                           const HttpOptions& options);
  ~HttpServer();  ///< Stop()
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// The port it listens on (the system's pick for port 0).
  int port() const;
  /// "http://127.0.0.1:8080/" or "https://…".
  std::string url() const;
  /// Stops accepting, finishes the requests in flight, joins the thread.
  void Stop();

 private:
  struct Impl;
  explicit HttpServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace armbench::dashboard
