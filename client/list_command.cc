#include "client/list_command.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/preset_catalog.h"
#include "client/runner.h"
#include "client/table.h"
#include "scenes/fault_kinds.h"

namespace armbench::client {
namespace {

absl::Status ListPresets(Connection& connection) {
  PresetCatalog catalog(connection);
  auto presets = catalog.All();
  if (!presets.ok()) return presets.status();
  std::vector<std::vector<std::string>> rows = {
      {"NAME", "DOF", "CONTROLLER", "DURATION", "DESCRIPTION"}};
  for (const v1::Preset& p : (*presets)->presets()) {
    rows.push_back({p.name(), absl::StrCat(p.scenario().scene().q0_size()),
                    ControllerName(p.scenario().controller()),
                    absl::StrCat(p.scenario().options().duration(), " s"), p.description()});
  }
  std::fputs(FormatTable(rows).c_str(), stdout);
  return absl::OkStatus();
}

absl::Status ListControllers(Connection& connection, const std::string& preset) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  v1::ListControllersRequest request;
  request.set_preset(preset);
  v1::ListControllersResponse response;
  const grpc::Status status = connection.stub().ListControllers(&context, request, &response);
  if (!status.ok()) return RpcError(status, connection.target());
  std::string out;
  for (const v1::ControllerInfo& c : response.controllers()) {
    absl::StrAppend(&out, c.name(), " — ", c.description(), "\n");
    std::vector<std::vector<std::string>> rows = {
        {"PARAMETER", "DEFAULT", "BOUNDS", "UNIT", "DOC"}};
    for (const v1::ParamInfo& p : c.params()) {
      rows.push_back({p.name(), p.default_value().empty() ? "\"\"" : p.default_value(),
                      p.bounds(), p.unit().empty() ? "-" : p.unit(), p.doc()});
    }
    if (c.params_size() > 0) out += FormatTable(rows, {.indent = "  "});
    out += "\n";
  }
  std::fputs(out.c_str(), stdout);
  return absl::OkStatus();
}

// The fault kinds beyond (af), from their table (scenes/fault_kinds.h): where each acts, its
// parameters with bounds and units, and what it does to the paper's assumptions.
absl::Status ListFaults() {
  std::string out;
  for (const scenes::FaultKindRow& row : scenes::FaultKinds()) {
    const bool actuator = row.place == scenes::FaultPlace::kActuator;
    absl::StrAppend(&out, actuator ? "faults.actuator_faults[]." : "faults.sensor_faults[].",
                    base::ToAbsl(row.name), " — ", base::ToAbsl(row.doc), "\n");
    absl::StrAppend(&out, "  shows in: ", base::ToAbsl(row.records), "; ",
                    base::ToAbsl(row.assumptions), "\n");
    std::vector<std::vector<std::string>> rows = {{"PARAMETER", "BOUNDS", "UNIT", "DOC"}};
    for (const scenes::FaultParam& p : row.params) {
      std::string bounds(scenes::FaultBoundText(p.bound));
      if (p.optional) bounds += ", optional";
      rows.push_back({std::string(p.name), bounds, p.unit.empty() ? "-" : std::string(p.unit),
                      std::string(p.doc)});
    }
    if (!row.params.empty()) out += FormatTable(rows, {.indent = "  "});
    out += "\n";
  }
  absl::StrAppend(&out,
                  "Every fault also has joint (1-based), t_start [s] (default 0) and t_end [s] "
                  "(default forever); a sensor fault has signal (SENSED_SIGNAL_Q or _DQ). "
                  "(u): the plant's input unit (N·m on an arm); (q): the sensed signal's "
                  "(rad or rad/s).\n");
  std::fputs(out.c_str(), stdout);
  return absl::OkStatus();
}

// The bundled arms (scene.arm.model): a line each, then their joints and limits.
absl::Status ListModels(Connection& connection) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  v1::ListModelsResponse response;
  const grpc::Status status =
      connection.stub().ListModels(&context, v1::ListModelsRequest(), &response);
  if (!status.ok()) return RpcError(status, connection.target());
  // Infinite limits are "none" (continuous joints, missing <limit> attributes).
  const auto limit = [](double v) {
    return std::isfinite(v) ? absl::StrCat(v) : std::string("none");
  };
  std::string out;
  for (const v1::ModelInfo& m : response.models()) {
    absl::StrAppend(&out, m.name(), " (", m.dof(), " DOF) — ", m.description(), "\n");
    std::vector<std::vector<std::string>> rows = {
        {"JOINT", "TYPE", "LOWER", "UPPER", "VELOCITY", "EFFORT", "DAMPING", "FRICTION"}};
    for (const v1::JointInfo& j : m.joints()) {
      rows.push_back({j.name(), j.type(), limit(j.lower()), limit(j.upper()),
                      limit(j.velocity_limit()), limit(j.effort_limit()),
                      absl::StrCat(j.damping()), absl::StrCat(j.friction())});
    }
    out += FormatTable(rows, {.indent = "  "});
    out += "\n";
  }
  std::fputs(out.c_str(), stdout);
  return absl::OkStatus();
}

class ListCommand final : public Command {
 public:
  explicit ListCommand(CLI::App* app) : Command(app) {
    app->add_option("what", what_, "presets | controllers | models | faults")
        ->check(CLI::IsMember({"presets", "controllers", "models", "faults"}));
    app->add_option("--preset", preset_, "controllers: report this preset's tuning");
  }

  absl::Status CheckUsage() override {
    if (what_.empty()) {
      return absl::InvalidArgumentError(
          "list: what to list? presets, controllers, models or faults");
    }
    return absl::OkStatus();
  }

  absl::StatusOr<Ending> Run(Connection& connection) override {
    const absl::Status listed = what_ == "faults"    ? ListFaults()
                                : what_ == "presets" ? ListPresets(connection)
                                : what_ == "models" ? ListModels(connection)
                                                    : ListControllers(connection, preset_);
    if (!listed.ok()) return listed;
    return Ending::kSuccess;
  }

 private:
  std::string what_;
  std::string preset_;
};

}  // namespace

std::unique_ptr<Command> AddListCommand(CLI::App& app) {
  return std::make_unique<ListCommand>(
      app.add_subcommand("list", "list presets, controllers, bundled arm models or fault kinds"));
}

}  // namespace armbench::client
