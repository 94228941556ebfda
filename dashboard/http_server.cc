#include "dashboard/http_server.h"

#include <httplib.h>

#include <atomic>
#include <fstream>
#include <semaphore>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "dashboard/api.h"
#include "dashboard/site_files.h"
#include "nlohmann/json.hpp"

namespace armbench::dashboard {
namespace {

using base::Check;
using base::FieldPath;

// cpp-httplib's thread pool with admission: a connection is handed to it only once one of its
// `threads` is free, so the accept loop waits (and further connections wait in the kernel's
// listen backlog) instead of queueing without bound.
class AdmittingPool final : public httplib::TaskQueue {
 public:
  explicit AdmittingPool(int threads)
      : pool_(static_cast<std::size_t>(threads)), free_(threads) {}
  void enqueue(std::function<void()> fn) override {
    free_.acquire();
    pool_.enqueue([this, fn = std::move(fn)] {
      fn();
      free_.release();
    });
  }
  void shutdown() override { pool_.shutdown(); }

 private:
  httplib::ThreadPool pool_;
  std::counting_semaphore<> free_;
};

absl::StatusOr<std::string> ReadFile(const std::string& path, std::string_view what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::FailedPreconditionError(
        absl::StrCat("cannot read ", base::ToAbsl(what), " ", path));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

absl::Status CheckOptions(const HttpOptions& o) {
  const FieldPath root;
  if (auto s = Check::AtLeast(root.Field("read_timeout_s"), o.read_timeout_s, 1); !s.ok()) return s;
  if (auto s = Check::AtLeast(root.Field("idle_timeout_s"), o.idle_timeout_s, 1); !s.ok()) return s;
  if (auto s = Check::AtLeast(root.Field("max_request_bytes"), o.max_request_bytes,
                              std::size_t{1});
      !s.ok()) {
    return s;
  }
  if (auto s = Check::AtLeast(root.Field("max_concurrent"), o.max_concurrent, 1); !s.ok()) return s;
  if (o.tls_cert.empty() != o.tls_key.empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key go together: give both or neither");
  }
  if (!o.tls_client_ca.empty() && o.tls_cert.empty()) {
    return absl::InvalidArgumentError("--tls-client-ca needs --tls-cert and --tls-key");
  }
  return absl::OkStatus();
}

// Headers of every answer: nothing from elsewhere may load (the site is served whole from here),
// and no type sniffing.
void Secure(httplib::Response& res) {
  res.set_header("Content-Security-Policy",
                 "default-src 'self'; img-src 'self' data:; style-src 'self'; "
                 "frame-ancestors 'none'");
  res.set_header("X-Content-Type-Options", "nosniff");
}

// An error answer's body, as the API's (dashboard/api.h): {"error": {"status", "message"}}.
std::string ErrorJson(int status, const std::string& message) {
  return nlohmann::json({{"error", {{"status", status}, {"message", message}}}}).dump();
}

}  // namespace

struct HttpServer::Impl {
  Api api;
  std::string chart_js;
  std::unique_ptr<httplib::Server> server;
  std::thread thread;
  std::atomic<bool> loop_ended{false};  ///< listen_after_bind returned
  int port{0};
  bool tls{false};
  std::string host;

  explicit Impl(store::Store& store) : api(store) {}
};

HttpServer::HttpServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

HttpServer::~HttpServer() { Stop(); }

absl::StatusOr<std::unique_ptr<HttpServer>> HttpServer::Start(store::Store& store,
                                                              const HttpOptions& options) {
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  auto impl = std::make_unique<Impl>(store);
  auto chart = ReadFile(options.chart_js, "Chart.js (Debian: apt-get install libjs-chart.js)");
  if (!chart.ok()) return chart.status();
  impl->chart_js = *std::move(chart);
  impl->host = options.host;
  if (!options.tls_cert.empty()) {
    for (const std::string* file : {&options.tls_cert, &options.tls_key, &options.tls_client_ca}) {
      if (file->empty()) continue;
      if (auto read = ReadFile(*file, "TLS file"); !read.ok()) return read.status();
    }
    auto tls = std::make_unique<httplib::SSLServer>(
        options.tls_cert.c_str(), options.tls_key.c_str(),
        options.tls_client_ca.empty() ? nullptr : options.tls_client_ca.c_str());
    if (!tls->is_valid()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "TLS: cannot use --tls-cert ", options.tls_cert, " with --tls-key ", options.tls_key,
          options.tls_client_ca.empty() ? "" : absl::StrCat(" and --tls-client-ca ",
                                                            options.tls_client_ca),
          " (not PEM, or the key is not the certificate's)"));
    }
    impl->server = std::move(tls);
    impl->tls = true;
  } else {
    impl->server = std::make_unique<httplib::Server>();
  }
  httplib::Server& server = *impl->server;
  const int threads = options.max_concurrent;
  server.new_task_queue = [threads] { return new AdmittingPool(threads); };
  server.set_read_timeout(options.read_timeout_s, 0);
  server.set_write_timeout(options.read_timeout_s, 0);
  server.set_keep_alive_timeout(options.idle_timeout_s);
  server.set_payload_max_length(options.max_request_bytes);
  // cpp-httplib's default sets SO_REUSEPORT, with which a second server binds a port in use
  // and the two share it silently: SO_REUSEADDR only (a restart may rebind at once).
  server.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });

  Impl* self = impl.get();
  for (const SiteFile& file : SiteFiles()) {
    server.Get(std::string(file.path), [file](const httplib::Request&, httplib::Response& res) {
      Secure(res);
      res.set_content(file.content.data(), file.content.size(),
                      absl::StrCat(base::ToAbsl(file.content_type), "; charset=utf-8").c_str());
    });
  }
  // Scripts go as application/x-javascript (a JavaScript MIME type to browsers): cpp-httplib
  // compresses text/* and application/javascript answers with Brotli at its highest quality on
  // every request, 1.4 s for Chart.js's 200 KB on this machine; loopback needs no compression.
  server.Get("/chart.js", [self](const httplib::Request&, httplib::Response& res) {
    Secure(res);
    res.set_header("Cache-Control", "max-age=86400");
    res.set_content(self->chart_js, "application/x-javascript; charset=utf-8");
  });
  server.Get("/api/.*", [self](const httplib::Request& req, httplib::Response& res) {
    Secure(res);
    const Answer answer = self->api.Get(req.path, req.params);
    res.status = answer.status;
    res.set_content(answer.body, "application/json; charset=utf-8");
  });
  // Anything else, and any other method: a JSON error (the site is read-only).
  server.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    Secure(res);
    const std::string message =
        res.status == 404 ? absl::StrCat("no such page: ", req.path)
                          : absl::StrCat("HTTP ", res.status, " for ", req.method, " ", req.path);
    res.set_content(ErrorJson(res.status, message), "application/json; charset=utf-8");
  });
  for (const char* method : {"POST", "PUT", "DELETE", "PATCH"}) {
    const auto refuse = [method](const httplib::Request&, httplib::Response& res) {
      res.status = 405;
      res.set_header("Allow", "GET");
      res.set_content(
          ErrorJson(405, absl::StrCat(method, ": the dashboard is read-only (GET only)")),
          "application/json; charset=utf-8");
    };
    if (std::string_view(method) == "POST") server.Post(".*", refuse);
    if (std::string_view(method) == "PUT") server.Put(".*", refuse);
    if (std::string_view(method) == "DELETE") server.Delete(".*", refuse);
    if (std::string_view(method) == "PATCH") server.Patch(".*", refuse);
  }

  if (options.port == 0) {
    impl->port = server.bind_to_any_port(options.host);
    if (impl->port < 0) impl->port = 0;
  } else if (server.bind_to_port(options.host, options.port)) {
    impl->port = options.port;
  }
  if (impl->port == 0) {
    return absl::UnavailableError(absl::StrCat("cannot listen on ", options.host, ":",
                                               options.port, " (in use, or not an address of "
                                               "this machine)"));
  }
  impl->thread = std::thread([self] {
    self->server->listen_after_bind();
    self->loop_ended = true;
  });
  return std::unique_ptr<HttpServer>(new HttpServer(std::move(impl)));
}

int HttpServer::port() const { return impl_->port; }

std::string HttpServer::url() const {
  return absl::StrCat(impl_->tls ? "https" : "http", "://", impl_->host, ":", impl_->port, "/");
}

void HttpServer::Stop() {
  if (!impl_ || !impl_->thread.joinable()) return;
  // A stop() before the accept loop runs is lost (it acts only on a running server), and
  // cpp-httplib 0.11 has no ready notification (wait_until_ready came with 0.12): yield until
  // the loop runs, microseconds after Start.
  while (!impl_->server->is_running() && !impl_->loop_ended) std::this_thread::yield();
  impl_->server->stop();
  impl_->thread.join();
}

}  // namespace armbench::dashboard
