#include "server/server.h"

#include <chrono>

#include "absl/strings/str_cat.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/health_check_service_interface.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_builder.h"
#include "spdlog/spdlog.h"

namespace armbench::server {
namespace {

// After the grace period and the cancellation, how long the streams get to say goodbye.
constexpr auto kCancelGrace = std::chrono::seconds(5);

std::chrono::steady_clock::duration Seconds(double s) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(s));
}

}  // namespace

Server::Server(const ServerOptions& options)
    : options_(options), service_(std::make_unique<Service>(options)) {}

absl::StatusOr<std::unique_ptr<Server>> Server::Start(const ServerOptions& options) {
  std::unique_ptr<Server> s(new Server(options));
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  if (!options.listen.empty()) {
    builder.AddListeningPort(options.listen, grpc::InsecureServerCredentials(), &s->port_);
  }
  // A second server on a taken port must fail, not silently share it.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.SetMaxReceiveMessageSize(options.max_request_bytes);
  builder.RegisterService(s->service_.get());
  s->server_ = builder.BuildAndStart();
  if (s->server_ == nullptr || (!options.listen.empty() && s->port_ == 0)) {
    return absl::UnavailableError(absl::StrCat(
        "cannot listen on ", options.listen,
        ": the address is in use (another armbench-server?) or invalid"));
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
    if (running > 0) {
      spdlog::info("shutting down: {} runs get a grace period of {} s", running,
                   options_.grace_period);
    }
    const auto deadline = std::chrono::steady_clock::now() + Seconds(options_.grace_period);
    if (!service_->WaitIdle(deadline)) {
      spdlog::warn("grace period over: cancelling {} runs", service_->pool().pending());
      service_->CancelAll();
    }
    server_->Shutdown(std::chrono::system_clock::now() + kCancelGrace);
    spdlog::info("armbench-server stopped");
  });
}

}  // namespace armbench::server
