#include "client/show_command.h"

#include <cstdio>
#include <string>

#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "client/preset_catalog.h"
#include "client/request.h"
#include "config/scenario_file.h"

namespace armbench::client {
namespace {

struct ShowOptions {
  std::string preset;
  std::string controller;      ///< --controller: show this controller's tuning; empty: the preset's
  bool standalone{false};
  double sample_rate_hz{0.0};  ///< > 0: write options.decimation for this rate; 0: not

  absl::Status Validate() const {
    return base::Check::NonNegative(base::FieldPath().Field("--sample-rate"), sample_rate_hz);
  }
};

// The preset's request, with the tuning of `options.controller` when one is asked for.
absl::StatusOr<v1::SimulateRequest> PresetRequest(const v1::Preset& preset,
                                                  const ShowOptions& options) {
  const v1::Scenario& s = preset.scenario();
  v1::SimulateRequest request;
  request.set_preset(preset.name());
  *request.mutable_scene() = s.scene();
  *request.mutable_faults() = s.faults();
  *request.mutable_reference() = s.reference();
  *request.mutable_options() = s.options();
  *request.mutable_controller() = s.controller();
  *request.mutable_params() = s.params();  // its named parameters and what they move
  *request.mutable_bindings() = s.bindings();
  if (options.controller.empty()) return request;
  if (auto status = CheckControllerName(options.controller); !status.ok()) return status;
  bool have = false;
  for (const v1::Controller& c : preset.controllers()) {
    if (ControllerName(c) == options.controller) {
      *request.mutable_controller() = c;
      have = true;
    }
  }
  if (!have) {
    return absl::InvalidArgumentError(absl::StrCat("preset '", options.preset,
                                                   "' has no tuning of controller '",
                                                   options.controller, "'"));
  }
  return request;
}

// --standalone and --sample-rate applied.
void Adjust(const ShowOptions& options, v1::SimulateRequest& request) {
  if (options.standalone) {
    // Means what it says: no preset to fall back to, so no clear_* flags are needed (an absent
    // or empty list is empty) and the sample rate is the run's to choose.
    request.clear_preset();
    request.mutable_faults()->clear_clear_actuators();
    request.mutable_faults()->clear_clear_disturbances();
    request.mutable_faults()->clear_clear_saturation_limits();
    request.mutable_faults()->clear_clear_actuator_faults();
    request.mutable_faults()->clear_clear_sensor_faults();
    request.mutable_scene()->clear_clear_payloads();
    request.mutable_options()->clear_decimation();
  }
  if (options.sample_rate_hz > 0) {
    request.mutable_options()->clear_decimation();
    ApplySampleRate(options.sample_rate_hz, request.options().dt(), request.mutable_options());
  }
}

// The file's opening comment: what it is and how to run it.
std::string Comment(const v1::Preset& preset, const ShowOptions& options) {
  if (!options.standalone) {
    return absl::StrCat("armbench scenario: preset ", preset.name(), ", fully resolved\n",
                        preset.description(),
                        "\nRun it: armbench run --scenario THIS.yaml --out DIR");
  }
  return absl::StrCat("armbench scenario: standalone copy of preset ", preset.name(),
                      " (no preset fallback: a deleted list is empty; options.decimation ",
                      options.sample_rate_hz > 0 ? "from --sample-rate" : "unset: every step",
                      ")\n", preset.description(),
                      "\nRun it: armbench run --scenario THIS.yaml --out DIR [--sample-rate HZ]");
}

class ShowCommand final : public Command {
 public:
  explicit ShowCommand(CLI::App* app) : Command(app) {
    app->add_option("preset", options_.preset, "preset name")->required();
    app->add_option("--controller", options_.controller, "show this controller's tuning");
    app->add_flag("--standalone", options_.standalone,
                  "a scenario without the preset: no preset fallback, no clear_* flags, no "
                  "options.decimation (a deleted list is empty)");
    app->add_option("--sample-rate", options_.sample_rate_hz,
                    "write options.decimation for this sample rate [Hz]")
        ->check(PositiveNumber());
  }

  absl::StatusOr<Ending> Run(Connection& connection) override {
    if (absl::Status s = options_.Validate(); !s.ok()) return s;
    PresetCatalog presets(connection);
    auto preset = presets.Find(options_.preset);
    if (!preset.ok()) return preset.status();
    auto request = PresetRequest(**preset, options_);
    if (!request.ok()) return request.status();
    Adjust(options_, *request);
    auto text = config::MessageToYamlText(*request, Comment(**preset, options_));
    if (!text.ok()) return text.status();
    std::fputs(text->c_str(), stdout);
    return Ending::kSuccess;
  }

 private:
  ShowOptions options_;
};

}  // namespace

std::unique_ptr<Command> AddShowCommand(CLI::App& app) {
  return std::make_unique<ShowCommand>(
      app.add_subcommand("show-preset", "print a preset's resolved request as YAML"));
}

}  // namespace armbench::client
