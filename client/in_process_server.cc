#include "client/in_process_server.h"

#include <spdlog/spdlog.h>

#include "server/server.h"

namespace armbench::client {
namespace {

class Impl final : public InProcessServer {
 public:
  explicit Impl(std::unique_ptr<server::Server> server)
      : server_(std::move(server)), channel_(server_->InProcessChannel()) {}
  ~Impl() override {
    channel_.reset();
    server_->Shutdown();
  }
  std::shared_ptr<grpc::Channel> channel() override { return channel_; }

 private:
  std::unique_ptr<server::Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<InProcessServer>> StartInProcessServer(const std::string& store,
                                                                      bool store_samples) {
  // The server logs a line per run; the CLI reports runs itself.
  spdlog::set_level(spdlog::level::warn);
  server::ServerOptions options;
  options.listen = "";  // in-process only
  options.store = store;
  options.store_samples = store_samples && !store.empty();
  auto server = server::Server::Start(options);
  if (!server.ok()) return server.status();
  return std::unique_ptr<InProcessServer>(new Impl(std::move(*server)));
}

}  // namespace armbench::client
