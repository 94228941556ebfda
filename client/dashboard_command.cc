#include "client/dashboard_command.h"

#include <cstdio>
#include <future>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/in_process_dashboard.h"

namespace armbench::client {
namespace {

class DashboardCommand final : public Command {
 public:
  explicit DashboardCommand(CLI::App* app) : Command(app) {
    app->add_option("--http", http_, "host:port to serve on (port 0: the system picks)")
        ->capture_default_str();
    app->add_option("--tls-cert", tls_.cert,
                    "serve HTTPS with this certificate chain (PEM); needs --tls-key")
        ->check(CLI::ExistingFile);
    app->add_option("--tls-key", tls_.key, "the private key of --tls-cert (PEM)")
        ->check(CLI::ExistingFile);
    app->add_option("--tls-client-ca", tls_.client_ca,
                    "require a client certificate signed by this CA (PEM)")
        ->check(CLI::ExistingFile);
  }

  absl::StatusOr<Ending> Run(Connection& connection) override {
    if (connection.target() != "in-process") {
      return absl::InvalidArgumentError(
          "armbench dashboard serves the CLI's own store (--store): drop --server; a remote "
          "server serves its store itself (armbench-server --store PATH --http HOST:PORT)");
    }
    if (connection.store().empty()) {
      return absl::InvalidArgumentError("armbench dashboard needs a store: drop --no-store");
    }
    auto dashboard = StartInProcessDashboard(http_, connection.store(), tls_);
    if (!dashboard.ok()) return dashboard.status();
    std::printf("armbench dashboard: %s on %s (Ctrl-C stops)\n", connection.store().c_str(),
                (*dashboard)->url().c_str());
    std::fflush(stdout);
    // Serves until SIGINT (client/interrupt.h: with no stream in flight it ends the process) or
    // SIGTERM.
    std::promise<void>().get_future().wait();
    return Ending::kSuccess;
  }

 private:
  std::string http_{"127.0.0.1:8080"};
  DashboardFiles tls_;
};

}  // namespace

std::unique_ptr<Command> AddDashboardCommand(CLI::App& app) {
  return std::make_unique<DashboardCommand>(app.add_subcommand(
      "dashboard", "serve the web dashboard of the results store (--store) until Ctrl-C"));
}

}  // namespace armbench::client
