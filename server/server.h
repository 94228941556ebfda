#pragma once
// armbench-server: the gRPC server around the Service, with health, reflection and shutdown.

#include <memory>
#include <mutex>

#include "absl/status/statusor.h"
#include "grpcpp/channel.h"
#include "grpcpp/server.h"
#include "server/options.h"
#include "server/service.h"

namespace armbench::server {

class Server {
 public:
  /// Binds `options.listen` (exclusively: no SO_REUSEPORT sharing) and starts serving. A port in
  /// use fails here with UNAVAILABLE naming the address.
  static absl::StatusOr<std::unique_ptr<Server>> Start(const ServerOptions& options);
  /// Shutdown() if it has not run.
  ~Server();

  /// The bound TCP port (the one picked when `listen` asked for port 0); 0 without TCP.
  int port() const { return port_; }
  /// A channel to this server that does not leave the process.
  std::shared_ptr<grpc::Channel> InProcessChannel();

  /// Health NOT_SERVING and new calls refused; running streams get `grace_period`, then are
  /// cancelled (each stops within one chunk); then the server stops. Idempotent.
  void Shutdown();

  Service& service() { return *service_; }

 private:
  Server(const ServerOptions& options);
  ServerOptions options_;
  std::unique_ptr<Service> service_;     // outlives server_
  std::unique_ptr<grpc::Server> server_;
  int port_{0};
  std::once_flag shutdown_;
};

}  // namespace armbench::server
