#include "client/in_process_dashboard.h"

#include "server/dashboard_listener.h"

namespace armbench::client {
namespace {

class Impl final : public InProcessDashboard {
 public:
  explicit Impl(std::unique_ptr<server::DashboardListener> listener)
      : listener_(std::move(listener)) {}
  std::string url() const override { return listener_->url(); }

 private:
  std::unique_ptr<server::DashboardListener> listener_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<InProcessDashboard>> StartInProcessDashboard(
    const std::string& http, const std::string& store, const DashboardFiles& tls) {
  server::ServerOptions options;
  options.listen = "";  // no gRPC listener: the dashboard alone
  options.http = http;
  options.store = store;
  options.tls = {.cert = tls.cert, .key = tls.key, .client_ca = tls.client_ca};
  auto listener = server::DashboardListener::Start(options);
  if (!listener.ok()) return listener.status();
  return std::unique_ptr<InProcessDashboard>(new Impl(*std::move(listener)));
}

}  // namespace armbench::client
