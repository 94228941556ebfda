#pragma once
// armbench-server: the gRPC server around the Service, with health, reflection and shutdown.

#include <functional>
#include <memory>
#include <string>
#include <mutex>

#include "absl/status/statusor.h"
#include "grpcpp/channel.h"
#include "grpcpp/server.h"
#include "server/options.h"
#include "server/service.h"

namespace armbench::server {

/// Called (from a gRPC thread) when gRPC reports that its listener failed to accept, e.g.
/// "Failed accept4: Too many open files": gRPC 1.51 then never accepts on that listener again,
/// so the process must be restarted (armbench-server then exits with a status of its own,
/// server/main.cc).
void SetListenerFailureHandler(std::function<void(const std::string& why)> handler);

class Server {
 public:
  /// Binds `options.listen` (exclusively: no SO_REUSEPORT sharing) and starts serving. Options
  /// out of their bounds fail with INVALID_ARGUMENT naming the flag (ServerOptions::Validate); a
  /// port in use fails with UNAVAILABLE naming the address.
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
  Server(const ServerOptions& options, std::unique_ptr<Service> service);
  ServerOptions options_;
  std::unique_ptr<Service> service_;     // outlives server_
  std::unique_ptr<grpc::Server> server_;
  int port_{0};
  std::once_flag shutdown_;
};

}  // namespace armbench::server
