#include "server/server.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "absl/strings/ascii.h"
#include "config/controller_proto.h"
#include "grpc/support/log.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/health_check_service_interface.h"
#include "grpcpp/resource_quota.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_builder.h"
#include "server/tls.h"
#include "spdlog/spdlog.h"

namespace armbench::server {
namespace {

// After the grace period and the cancellation, how long the streams get to send their
// summaries before they are aborted (a client that stopped reading never takes them).
constexpr auto kSummaryGrace = std::chrono::milliseconds(500);
// After the abort, gRPC's own shutdown deadline: every handler returns at once by then, so this
// only bounds what is not ours (a health Watch, a stuck unary call).
constexpr auto kAbortGrace = std::chrono::seconds(1);

// gRPC core's log goes through spdlog (so --log-level applies), except during Start(), when
// its errors are collected instead: a taken port would otherwise print core's multi-line error
// dump before our one clear line.
std::mutex log_mu;  // guards log_capture and listener_failure
std::string* log_capture = nullptr;  // guarded by log_mu

// Shared so that the hook runs off log_mu while a new one may be set.
std::shared_ptr<const std::function<void(const std::string&)>> listener_failure;  // guarded by log_mu

void RouteGrpcLog(gpr_log_func_args* args) {
  std::shared_ptr<const std::function<void(const std::string&)>> on_listener_failure;
  bool captured = false;
  {
    std::lock_guard lock(log_mu);
    // tcp_server_posix.cc: on any accept4 error but EAGAIN/ECONNABORTED (EMFILE, ENFILE,
    // ENOBUFS) gRPC 1.51 logs this and stops accepting on the listener for good.
    if (absl::StrContains(args->message, "Failed accept4")) on_listener_failure = listener_failure;
    if (log_capture != nullptr) {
      if (args->severity == GPR_LOG_SEVERITY_ERROR) {
        absl::StrAppend(log_capture, args->message, "\n");
      }
      captured = true;
    }
  }
  if (on_listener_failure != nullptr) (*on_listener_failure)(args->message);  // off the lock
  if (captured) return;
  const auto level = args->severity == GPR_LOG_SEVERITY_ERROR  ? spdlog::level::err
                     : args->severity == GPR_LOG_SEVERITY_INFO ? spdlog::level::info
                                                               : spdlog::level::debug;
  spdlog::log(level, "grpc {}:{}: {}", args->file, args->line, args->message);
}

void RouteGrpcLogOnce() {
  static std::once_flag routed;
  std::call_once(routed, [] { gpr_set_log_function(RouteGrpcLog); });
}

// Collects gRPC's errors for its lifetime; one at a time (Start() calls are serialized).
class StartupLog {
 public:
  StartupLog() : serial_(Serial()) {
    RouteGrpcLogOnce();
    std::lock_guard lock(log_mu);
    log_capture = &text_;
  }
  ~StartupLog() {
    std::lock_guard lock(log_mu);
    log_capture = nullptr;
  }
  std::string text() const {
    std::lock_guard lock(log_mu);
    return text_;
  }

 private:
  // Serializes Start() calls: held across BuildAndStart, since core's log has one capture.
  static std::mutex& Serial() {
    static std::mutex mu;
    return mu;
  }
  std::lock_guard<std::mutex> serial_;
  std::string text_;
};

// `key:"value"` in gRPC's error dump, or empty.
absl::string_view Field(absl::string_view dump, absl::string_view key) {
  const std::string needle = absl::StrCat(key, ":\"");
  const auto at = dump.find(needle);
  if (at == absl::string_view::npos) return {};
  const auto begin = at + needle.size();
  const auto end = dump.find('"', begin);
  return end == absl::string_view::npos ? absl::string_view{} : dump.substr(begin, end - begin);
}

// Why binding failed, in a few words, from gRPC's error dump: "bind: Address already in use";
// else core's first message without its {…} details; else a guess.
std::string BindFailure(absl::string_view dump) {
  const absl::string_view os_error = Field(dump, "os_error");
  if (!os_error.empty()) {
    const absl::string_view syscall = Field(dump, "syscall");
    return syscall.empty() ? std::string(os_error) : absl::StrCat(syscall, ": ", os_error);
  }
  absl::string_view first = dump.substr(0, dump.find_first_of("{\n"));
  absl::ConsumePrefix(&first, "UNKNOWN:");
  first = absl::StripTrailingAsciiWhitespace(first);
  if (!first.empty()) return std::string(first.substr(0, 300));
  return "the address is in use or invalid";
}

// The wait for a keepalive ping's ack before the connection is closed as dead [s] (the pings
// themselves: PingInterval in server/options.h).
constexpr double kKeepaliveTimeout = 20.0;

// Seconds as a channel argument's milliseconds (capped at INT_MAX: "never" in practice).
int Millis(double s) { return static_cast<int>(std::clamp(s * 1e3, 1.0, 2147483647.0)); }

std::chrono::steady_clock::duration Seconds(double s) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(s));
}

}  // namespace

void SetListenerFailureHandler(std::function<void(const std::string& why)> handler) {
  RouteGrpcLogOnce();
  auto shared = handler ? std::make_shared<const std::function<void(const std::string&)>>(
                              std::move(handler))
                        : nullptr;
  std::lock_guard lock(log_mu);
  listener_failure = std::move(shared);
}

Server::Server(const ServerOptions& options, std::unique_ptr<Service> service)
    : options_(options), service_(std::move(service)) {}

absl::StatusOr<std::unique_ptr<Server>> Server::Start(const ServerOptions& options) {
  // A build whose controller registry and proto disagree would drop or ignore parameters: refuse
  // to serve (the tests check the same, CheckControllerSchemas in controller_proto.h).
  if (absl::Status schemas = config::CheckControllerSchemas(); !schemas.ok()) {
    return absl::InternalError(absl::StrCat("controller registry and proto differ: ",
                                            schemas.message()));
  }
  // Options out of their bounds (a test's, a caller's) are refused as the flags would be, naming
  // the flag: nothing is clamped or defaulted.
  auto service = Service::Create(options);
  if (!service.ok()) return service.status();
  std::unique_ptr<Server> s(new Server(options, *std::move(service)));
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  auto credentials = MakeServerCredentials(options.tls);
  if (!credentials.ok()) return credentials.status();
  grpc::ServerBuilder builder;
  if (!options.listen.empty()) {
    builder.AddListeningPort(options.listen, *credentials, &s->port_);
  }
  // A second server on a taken port must fail, not silently share it.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  // What one client may hold: connections without calls are closed after
  // --max-connection-idle, connections that never complete the HTTP/2 handshake after
  // --handshake-timeout, dead peers are found by keepalive pings; one connection carries at
  // most --max-streams-per-connection calls (every call is a reactor: no handler threads to
  // bound). The keepalive pings also make
  // a slow reader's window updates arrive (PingInterval): the stall watchdog sees its progress.
  // gRPC 1.51 throttles a server's pings to one per half keepalive time and exempts servers
  // from the pings-without-data limit, so the interval is what the client gets.
  builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_IDLE_MS, Millis(options.max_connection_idle));
  builder.AddChannelArgument(GRPC_ARG_SERVER_HANDSHAKE_TIMEOUT_MS,
                             Millis(options.handshake_timeout));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, Millis(PingInterval(options)));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, Millis(kKeepaliveTimeout));
  builder.AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS, options.max_streams_per_connection);
  builder.SetMaxReceiveMessageSize(options.max_request_bytes);
  builder.RegisterService(s->service_.get());
  std::string startup_errors;
  {
    const StartupLog log;
    s->server_ = builder.BuildAndStart();
    startup_errors = log.text();
  }
  if (s->server_ == nullptr || (!options.listen.empty() && s->port_ == 0)) {
    std::string cause = BindFailure(startup_errors);
    if (absl::StrContains(cause, "in use")) absl::StrAppend(&cause, " (another armbench-server?)");
    if (options.tls.enabled()) {
      absl::StrAppend(&cause, " (TLS is on: do --tls-cert and --tls-key form a pair?)");
    }
    return absl::UnavailableError(absl::StrCat("cannot listen on ", options.listen, ": ", cause));
  }
  if (!startup_errors.empty()) spdlog::warn("grpc at startup: {}", startup_errors);
  if (!options.tls.enabled() && !IsLoopbackOnly(options.listen)) {
    spdlog::warn("listening on {} without TLS: anyone who can reach it can run simulations and "
                 "read every stream in plaintext (use --tls-cert/--tls-key, and "
                 "--tls-client-ca to admit only clients with a certificate)",
                 options.listen);
  }
  if (auto* health = s->server_->GetHealthCheckService()) {
    health->SetServingStatus(true);
    health->SetServingStatus(std::string(v1::ArmBench::service_full_name()), true);
  }
  return s;
}

Server::~Server() { Shutdown(); }

std::shared_ptr<grpc::Channel> Server::InProcessChannel() {
  return server_->InProcessChannel(grpc::ChannelArguments());
}

void Server::Shutdown() {
  std::call_once(shutdown_, [this] {
    if (server_ == nullptr) return;  // never started
    if (auto* health = server_->GetHealthCheckService()) health->SetServingStatus(false);
    service_->BeginDrain();
    const int running = service_->pool().pending();
    if (running > 0 || service_->live_calls() > 0) {
      spdlog::info("shutting down: {} runs ({} streams) get a grace period of {} s", running,
                   service_->live_calls(), options_.grace_period);
    }
    const auto deadline = std::chrono::steady_clock::now() + Seconds(options_.grace_period);
    if (!service_->WaitIdle(deadline)) {
      spdlog::warn("grace period over: cancelling {} runs", service_->pool().pending());
      service_->CancelAll();
      if (!service_->WaitIdle(std::chrono::steady_clock::now() + kSummaryGrace)) {
        spdlog::warn("{} streams still open (clients not reading?): aborting them",
                     service_->live_calls());
        service_->AbortAll();
      }
    }
    server_->Shutdown(std::chrono::system_clock::now() + kAbortGrace);
    spdlog::info("armbench-server stopped");
  });
}

}  // namespace armbench::server
