#pragma once
// The client's connection: a remote armbench server (--server host:port), or an in-process
// server started here and reached over an in-process channel, so every command works with
// nothing else running.

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.grpc.pb.h"

namespace armbench::client {

/// The service config of every remote channel: calls spread over the target's addresses.
inline constexpr char kRoundRobinServiceConfig[] =
    R"({"loadBalancingConfig": [{"round_robin": {}}]})";

/// --idle-timeout's default.
inline constexpr std::chrono::seconds kDefaultIdleTimeout{60};

/// The gRPC target for --server: one "host:port" as given (a DNS name may resolve to several
/// replicas, e.g. a Kubernetes headless service), or a comma-separated list of IP addresses
/// ("127.0.0.1:5001,127.0.0.1:5002" → "ipv4:127.0.0.1:5001,127.0.0.1:5002").
absl::StatusOr<std::string> ChannelTarget(const std::string& servers);

/// TLS towards a remote server (--tls-ca, --tls-cert, --tls-key); all empty: plaintext.
struct ClientTls {
  std::string ca;    ///< PEM file of the CA that signed the server's certificate; empty with
                     ///< cert/key set: the system's trusted roots
  std::string cert;  ///< mutual TLS: this client's certificate (PEM); needs `key`
  std::string key;   ///< its private key (PEM)
  bool enabled() const { return !ca.empty() || !cert.empty() || !key.empty(); }
};

/// The channel credentials for `tls`: insecure when it is empty, else TLS verifying the server
/// against `tls.ca` and presenting the client certificate if one is given. File errors name the
/// flag ("--tls-ca: cannot read 'ca.pem': No such file or directory").
absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> MakeChannelCredentials(
    const ClientTls& tls);

class Connection {
 public:
  /// `server` empty: start an in-process server; else "host:port" or a list of replicas (see
  /// ChannelTarget), calls spread over them round_robin; checked reachable within
  /// `connect_timeout` (an unreachable server is an error naming the address; of a list, one
  /// replica up is enough). Over TLS when `tls` says so, every replica verified against
  /// `tls.ca` (a TLS handshake that fails is reported as unreachable, naming TLS); the replicas
  /// of a list must then share one host, the name their certificates must carry.
  static absl::StatusOr<std::unique_ptr<Connection>> Open(
      const std::string& server,
      std::chrono::milliseconds connect_timeout = std::chrono::seconds(5),
      const ClientTls& tls = {}, const std::string& in_process_store = "",
      bool store_samples = false);
  ~Connection();

  v1::ArmBench::Stub& stub() { return *stub_; }
  /// "in-process" or the address.
  const std::string& target() const { return target_; }
  /// The in-process server's results store; empty with --server or --no-store.
  const std::string& store() const { return store_; }
  /// How long a stream may send nothing before the client gives up on it (--idle-timeout; see
  /// client/stream_check.h's IdleWatchdog).
  std::chrono::milliseconds idle_timeout() const { return idle_timeout_; }
  void set_idle_timeout(std::chrono::milliseconds timeout) { idle_timeout_ = timeout; }
  /// What every run asked for over this connection says about itself (--tag, the command
  /// line): RunSimulate, RunCompare and a study's sweeps send it in their requests' context.
  const v1::RunContext& run_context() const { return run_context_; }
  void set_run_context(v1::RunContext context) { run_context_ = std::move(context); }

 private:
  Connection() = default;
  struct InProcess;
  std::unique_ptr<InProcess> in_process_;  // keeps the server alive; destroyed after the stub
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::ArmBench::Stub> stub_;
  std::string target_;
  std::string store_;
  std::chrono::milliseconds idle_timeout_{kDefaultIdleTimeout};
  v1::RunContext run_context_;
};

/// `request` with `context` in its RunContext: the request's own tags win, its command line and
/// group stay when set.
template <class Request>
Request WithRunContext(Request request, const v1::RunContext& context) {
  v1::RunContext merged = context;
  for (const auto& [key, value] : request.context().tags()) (*merged.mutable_tags())[key] = value;
  if (!request.context().command_line().empty()) {
    merged.set_command_line(request.context().command_line());
  }
  if (!request.context().group().empty()) merged.set_group(request.context().group());
  *request.mutable_context() = std::move(merged);
  return request;
}

/// A gRPC status as one line for the user: "invalid request: controller.proposed.k: must be > 0,
/// got -1", "server unavailable at 127.0.0.1:50051: ...".
std::string DescribeRpcError(const grpc::Status& status, const std::string& target);

/// A failed call as an absl::Status with the call's own code (gRPC and absl number their codes
/// alike) and DescribeRpcError's message, marked FromCall (client/exit_code.h), so that the code
/// reaches the exit status.
absl::Status RpcError(const grpc::Status& status, const std::string& target);

}  // namespace armbench::client
