#include "client/connection.h"

#include <arpa/inet.h>

#include "absl/status/status.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "client/exit_code.h"
#include "client/in_process_server.h"
#include "config/pem_file.h"

namespace armbench::client {
namespace {

constexpr int kMaxMessageBytes = 64 << 20;

// "host:port" with a numeric port; the host part is returned in `host`.
absl::Status CheckAddress(const std::string& server, std::string* host) {
  const std::size_t colon = server.rfind(':');
  const auto bad = [&] {
    return absl::InvalidArgumentError(
        absl::StrCat("--server: expected host:port, got '", server, "'"));
  };
  if (colon == std::string::npos || colon == 0 || colon + 1 == server.size()) return bad();
  for (std::size_t i = colon + 1; i < server.size(); ++i) {
    if (!absl::ascii_isdigit(static_cast<unsigned char>(server[i]))) return bad();
  }
  *host = server.substr(0, colon);
  return absl::OkStatus();
}

bool IsIpv4(const std::string& host) {
  in_addr unused{};
  return inet_pton(AF_INET, host.c_str(), &unused) == 1;
}

bool IsBracketedIpv6(const std::string& host) {
  if (host.size() < 3 || host.front() != '[' || host.back() != ']') return false;
  in6_addr unused{};
  return inet_pton(AF_INET6, host.substr(1, host.size() - 2).c_str(), &unused) == 1;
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
    auto ca = config::ReadPemFile("--tls-ca", tls.ca);
    if (!ca.ok()) return ca.status();
    ssl.pem_root_certs = *std::move(ca);
  }
  if (!tls.cert.empty()) {
    auto cert = config::ReadPemFile("--tls-cert", tls.cert);
    if (!cert.ok()) return cert.status();
    auto key = config::ReadPemFile("--tls-key", tls.key);
    if (!key.ok()) return key.status();
    ssl.pem_cert_chain = *std::move(cert);
    ssl.pem_private_key = *std::move(key);
  }
  return grpc::SslCredentials(ssl);
}

// Over TLS every replica's certificate is verified against one name. gRPC would take the whole
// address list as that name, so a list must share one host, which is then the name (replicas
// on one machine); replicas on several hosts are one DNS name that resolves to each of them.
absl::StatusOr<std::string> TlsNameOfList(const std::string& servers) {
  std::string common;
  for (absl::string_view entry : absl::StrSplit(servers, ',', absl::SkipWhitespace())) {
    std::string host;
    if (auto status = CheckAddress(std::string(absl::StripAsciiWhitespace(entry)), &host);
        !status.ok()) {
      return status;
    }
    if (host.size() > 2 && host.front() == '[') host = host.substr(1, host.size() - 2);
    if (!common.empty() && host != common) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--server: over TLS a list of replicas must share one host (got '", servers,
          "'); for replicas on several hosts give one DNS name that resolves to every replica "
          "and that their certificates carry"));
    }
    common = host;
  }
  return common;
}

absl::StatusOr<std::string> ChannelTarget(const std::string& servers) {
  std::vector<std::string> list = absl::StrSplit(servers, ',', absl::SkipWhitespace());
  for (std::string& s : list) s = std::string(absl::StripAsciiWhitespace(s));
  if (list.empty()) return absl::InvalidArgumentError("--server: no address given");
  std::vector<std::string> hosts;
  for (const std::string& s : list) {
    std::string host;
    if (auto status = CheckAddress(s, &host); !status.ok()) return status;
    hosts.push_back(host);
  }
  if (list.size() == 1) return list.front();  // a name may resolve to many addresses (DNS)
  bool v4 = true, v6 = true;
  for (const std::string& host : hosts) {
    v4 = v4 && IsIpv4(host);
    v6 = v6 && IsBracketedIpv6(host);
  }
  if (!v4 && !v6) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--server: a list of replicas must be IP addresses of one family (got '", servers,
        "'); for host names give one DNS name that resolves to every replica"));
  }
  return absl::StrCat(v4 ? "ipv4:" : "ipv6:", absl::StrJoin(list, ","));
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
    const std::string& server, std::chrono::milliseconds connect_timeout, const ClientTls& tls,
    const std::string& in_process_store, bool store_samples) {
  std::unique_ptr<Connection> connection(new Connection());
  if (server.empty() && tls.enabled()) {
    return absl::InvalidArgumentError(
        "--tls-ca, --tls-cert and --tls-key need --server (the in-process server needs no TLS)");
  }
  if (server.empty()) {
    auto started = StartInProcessServer(in_process_store, store_samples);
    if (!started.ok()) return started.status();
    connection->in_process_ = std::make_unique<InProcess>();
    connection->in_process_->server = std::move(*started);
    connection->channel_ = connection->in_process_->server->channel();
    connection->target_ = "in-process";
    connection->store_ = in_process_store;
  } else {
    auto target = ChannelTarget(server);
    if (!target.ok()) return target.status();
    auto credentials = MakeChannelCredentials(tls);
    if (!credentials.ok()) return credentials.status();
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(kMaxMessageBytes);
    // Every call to the next replica of the target's addresses (gRPC's own load balancing).
    args.SetServiceConfigJSON(kRoundRobinServiceConfig);
    // A replica that stops answering is noticed while a long run streams nothing.
    args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 10'000);
    args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 5'000);
    if (tls.enabled() && server.find(',') != std::string::npos) {
      auto name = TlsNameOfList(server);
      if (!name.ok()) return name.status();
      args.SetSslTargetNameOverride(*name);
    }
    auto channel = grpc::CreateCustomChannel(*target, *credentials, args);
    // Fail fast: wait for READY, give up at the first TRANSIENT_FAILURE or the timeout.
    const auto deadline = std::chrono::system_clock::now() + connect_timeout;
    grpc_connectivity_state state = channel->GetState(/*try_to_connect=*/true);
    while (state != GRPC_CHANNEL_READY) {
      if (state == GRPC_CHANNEL_SHUTDOWN || (state == GRPC_CHANNEL_TRANSIENT_FAILURE &&
                                             server.find(',') == std::string::npos)) {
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
  return FromCall(absl::Status(static_cast<absl::StatusCode>(status.error_code()),
                               DescribeRpcError(status, target)));
}

}  // namespace armbench::client
