#include "client/stability_command.h"

#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_join.h"
#include "client/figures/stability_figures.h"
#include "client/manifest.h"
#include "client/request_flags.h"
#include "client/stability.h"
#include "client/stopwatch.h"

namespace armbench::client {
namespace {

class StabilityCommand final : public Command {
 public:
  explicit StabilityCommand(CLI::App* app) : Command(app) {
    flags_.Add(app);
    flags_.AddFormats(app);
    app->add_option("--controllers", controllers_, "controllers, comma separated")
        ->required()
        ->delimiter(',');
    AddSettings(app);
  }

  absl::Status CheckUsage() override { return flags_.CheckUsage(); }

  absl::StatusOr<Ending> Run(Connection& connection) override {
    const Stopwatch wall;
    const OutputOptions& output = flags_.output();
    if (absl::Status s = output.Validate(); !s.ok()) return s;
    if (absl::Status s = settings_.Validate(); !s.ok()) return s;
    auto request = Request();
    if (!request.ok()) return request.status();
    // The directory holds one run, as for run and compare: the previous one's files go first.
    if (auto status = ClearForNewRun(output.out_dir); !status.ok()) return status;
    grpc::ClientContext context;  // no deadline: a study takes as long as its runs
    v1::StabilityResponse response;
    const grpc::Status rpc = connection.stub().Stability(&context, *request, &response);
    if (!rpc.ok()) return RpcError(rpc, connection.target());
    std::printf("stability %s: %s (%.2f s wall)\n\n%s",
                request->preset().empty() ? "scenario" : request->preset().c_str(),
                absl::StrJoin(controllers_, ", ").c_str(), wall.seconds(),
                FormatStabilityTable(response).c_str());
    std::vector<std::string> written;
    if (output.plots) Draw(response, written);
    if (auto status = WriteManifest(output.out_dir, "stability", written); !status.ok()) {
      return status;
    }
    return Ending::kSuccess;
  }

 private:
  void AddSettings(CLI::App* app) {
    StabilitySettings& s = settings_;
    app->add_option("--dt-low", s.dt_low, "reference dt, the bracket's low end [s] (1e-5)")
        ->check(PositiveNumber());
    app->add_option("--dt-high", s.dt_high, "the dt bracket's top [s] (1e-3)")
        ->check(PositiveNumber());
    app->add_option("--period-low", s.period_low,
                    "reference control period [s] (default: options.dt)")
        ->check(PositiveNumber());
    app->add_option("--period-high", s.period_high,
                    "the control-period bracket's top [s] (100·dt)")
        ->check(PositiveNumber());
    app->add_flag("--no-control-period", s.skip_control_period, "skip the control-period study");
    app->add_option("--metric", s.metric, "metric compared (max_abs_e_tail)");
    app->add_option("--tolerance", s.tolerance,
                    "allowed |metric - reference|: a percentage of the reference run's metric "
                    "(10%, the default) or an amount in the metric's unit (0.001)");
    app->add_option("--resolution", s.resolution, "bisect until high/low <= 1 + this (0.1)")
        ->check(PositiveNumber());
  }

  absl::StatusOr<v1::StabilityRequest> Request() const {
    auto compare = CompareRequestOf(flags_.spec(), controllers_);
    if (!compare.ok()) return compare.status();
    return ToStabilityRequest(*compare, settings_);
  }

  // The figure; no figure is no failure (said on stderr).
  void Draw(const v1::StabilityResponse& response, std::vector<std::string>& written) const {
    const OutputOptions& output = flags_.output();
    auto files = WriteStabilityFigures(response, output.out_dir, output.formats,
                                       output.figure_size.width_in, &written);
    if (files.ok()) {
      std::printf("\nfigures: %s\n", absl::StrJoin(*files, ", ").c_str());
    } else {
      std::fprintf(stderr, "armbench: no figure: %s\n",
                   std::string(files.status().message()).c_str());
    }
  }

  RequestFlags flags_;
  std::vector<std::string> controllers_;
  StabilitySettings settings_;
};

}  // namespace

std::unique_ptr<Command> AddStabilityCommand(CLI::App& app) {
  return std::make_unique<StabilityCommand>(app.add_subcommand(
      "stability", "the step-size study: the largest dt and control period per controller"));
}

}  // namespace armbench::client
