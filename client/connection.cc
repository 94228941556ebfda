#include "client/connection.h"

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "client/in_process_server.h"
#include "server/tls.h"

namespace armbench::client {
namespace {

constexpr int kMaxMessageBytes = 64 << 20;

absl::Status CheckAddress(const std::string& server) {
  const std::size_t colon = server.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == server.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--server: expected host:port, got '", server, "'"));
  }
  for (std::size_t i = colon + 1; i < server.size(); ++i) {
    if (!absl::ascii_isdigit(static_cast<unsigned char>(server[i]))) {
      return absl::InvalidArgumentError(
          absl::StrCat("--server: expected host:port, got '", server, "'"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> MakeChannelCredentials(
    const ClientTls& tls) {
  if (!tls.enabled()) return grpc::InsecureChannelCredentials();
  if (tls.cert.empty() != tls.key.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(tls.cert.empty() ? "--tls-key" : "--tls-cert",
                     ": a client certificate needs both --tls-cert and --tls-key"));
  }
  grpc::SslCredentialsOptions ssl;
  if (!tls.ca.empty()) {
    auto ca = server::ReadPemFile("--tls-ca", tls.ca);
    if (!ca.ok()) return ca.status();
    ssl.pem_root_certs = *std::move(ca);
  }
  if (!tls.cert.empty()) {
    auto cert = server::ReadPemFile("--tls-cert", tls.cert);
    if (!cert.ok()) return cert.status();
    auto key = server::ReadPemFile("--tls-key", tls.key);
    if (!key.ok()) return key.status();
    ssl.pem_cert_chain = *std::move(cert);
    ssl.pem_private_key = *std::move(key);
  }
  return grpc::SslCredentials(ssl);
}

struct Connection::InProcess {
  std::unique_ptr<InProcessServer> server;
};

Connection::~Connection() {
  stub_.reset();
  channel_.reset();
  in_process_.reset();
}

absl::StatusOr<std::unique_ptr<Connection>> Connection::Open(
    const std::string& server, std::chrono::milliseconds connect_timeout, const ClientTls& tls) {
  std::unique_ptr<Connection> connection(new Connection());
  if (server.empty() && tls.enabled()) {
    return absl::InvalidArgumentError(
        "--tls-ca, --tls-cert and --tls-key need --server (the in-process server needs no TLS)");
  }
  if (server.empty()) {
    auto started = StartInProcessServer();
    if (!started.ok()) return started.status();
    connection->in_process_ = std::make_unique<InProcess>();
    connection->in_process_->server = std::move(*started);
    connection->channel_ = connection->in_process_->server->channel();
    connection->target_ = "in-process";
  } else {
    if (auto status = CheckAddress(server); !status.ok()) return status;
    auto credentials = MakeChannelCredentials(tls);
    if (!credentials.ok()) return credentials.status();
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(kMaxMessageBytes);
    auto channel = grpc::CreateCustomChannel(server, *credentials, args);
    // Fail fast: wait for READY, give up at the first TRANSIENT_FAILURE or the timeout.
    const auto deadline = std::chrono::system_clock::now() + connect_timeout;
    grpc_connectivity_state state = channel->GetState(/*try_to_connect=*/true);
    while (state != GRPC_CHANNEL_READY) {
      if (state == GRPC_CHANNEL_TRANSIENT_FAILURE || state == GRPC_CHANNEL_SHUTDOWN) {
        return absl::UnavailableError(
            absl::StrCat("cannot reach the armbench server at ", server,
                         tls.enabled() ? " (connection or TLS handshake failed; is armbench-server "
                                         "running there with TLS, signed by --tls-ca?)"
                                       : " (connection failed; is armbench-server running there, "
                                         "without TLS?)"));
      }
      if (!channel->WaitForStateChange(state, deadline)) {
        return absl::DeadlineExceededError(absl::StrCat(
            "cannot reach the armbench server at ", server, " (no answer within ",
            static_cast<double>(connect_timeout.count()) / 1000.0, " s)"));
      }
      state = channel->GetState(/*try_to_connect=*/true);
    }
    connection->channel_ = std::move(channel);
    connection->target_ = server;
  }
  connection->stub_ = v1::ArmBench::NewStub(connection->channel_);
  return connection;
}

std::string DescribeRpcError(const grpc::Status& status, const std::string& target) {
  switch (status.error_code()) {
    case grpc::StatusCode::INVALID_ARGUMENT:
      return absl::StrCat("invalid request: ", status.error_message());
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return absl::StrCat("refused by the server (over a limit): ", status.error_message());
    case grpc::StatusCode::UNAVAILABLE:
      return absl::StrCat("server unavailable at ", target, ": ", status.error_message());
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return absl::StrCat("deadline exceeded: ", status.error_message());
    case grpc::StatusCode::CANCELLED:
      return absl::StrCat("cancelled: ", status.error_message());
    default:
      return absl::StrCat("server error (", static_cast<int>(status.error_code()), "): ",
                          status.error_message());
  }
}

absl::Status RpcError(const grpc::Status& status, const std::string& target) {
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()),
                      DescribeRpcError(status, target));
}

int ExitCodeFor(absl::StatusCode code) {
  switch (code) {
    case absl::StatusCode::kOk: return 0;
    case absl::StatusCode::kInvalidArgument: return 3;
    case absl::StatusCode::kResourceExhausted: return 4;
    case absl::StatusCode::kUnavailable: return 5;
    case absl::StatusCode::kDeadlineExceeded: return 6;
    case absl::StatusCode::kCancelled: return 7;
    default: return 8;
  }
}

}  // namespace armbench::client
