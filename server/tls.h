#pragma once
// TLS for armbench-server: server credentials from PEM files (--tls-cert, --tls-key) and, with
// --tls-client-ca, mutual TLS (every client must present a certificate signed by that CA).
// Without TLS, the server speaks plaintext HTTP/2: fine on loopback, a warning elsewhere.

#include <memory>
#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"

namespace grpc {
class ServerCredentials;
}  // namespace grpc

namespace armbench::server {

/// The server's TLS files; all empty: plaintext.
struct TlsFiles {
  std::string cert;       ///< --tls-cert: the server's certificate chain (PEM)
  std::string key;        ///< --tls-key: its private key (PEM)
  std::string client_ca;  ///< --tls-client-ca: CA whose client certificates are required (PEM)
  bool enabled() const { return !cert.empty() || !key.empty() || !client_ca.empty(); }
};

/// Insecure credentials when `files` is empty; else TLS, requiring and verifying client
/// certificates when `files.client_ca` is set. A certificate without its key (or the reverse),
/// or a client CA without a server certificate, is an INVALID_ARGUMENT naming the flags.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const TlsFiles& files);

/// True when `listen` ("host:port") only accepts connections from this machine: a host of
/// localhost, 127.x.y.z or [::1], a unix: socket, or no address at all (in-process). Any other
/// host, the wildcards 0.0.0.0 and [::] and an empty host (":50051") included, is reachable
/// from the network.
bool IsLoopbackOnly(absl::string_view listen);

}  // namespace armbench::server
