#include "client/request.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "absl/strings/ascii.h"
#include "config/overrides.h"
#include "config/scenario_file.h"
#include "scenes/urdf_arm.h"

namespace armbench::client {

using config::ApplySetOverride;
using config::LoadYamlFile;
using config::ParseSetOverride;
using config::YamlToMessage;

std::vector<std::string> ControllerNames() {
  std::vector<std::string> names;
  const auto* oneof = v1::Controller::descriptor()->FindOneofByName("params");
  for (int i = 0; i < oneof->field_count(); ++i) names.push_back(oneof->field(i)->name());
  return names;
}

absl::Status CheckControllerName(const std::string& name) {
  const auto names = ControllerNames();
  if (std::find(names.begin(), names.end(), name) != names.end()) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("unknown controller '", name, "' (known: ",
                                                 absl::StrJoin(names, ", "), ")"));
}

namespace {
// A key of the `controller:` mapping: a controller's name (YAML also allows a list or a mapping
// as a key, which names nothing).
absl::StatusOr<std::string> ControllerKey(const YAML::Node& key, const std::string& where) {
  if (key.IsScalar()) return key.Scalar();
  return absl::InvalidArgumentError(absl::StrCat(
      where, ": controller: expected controller names as keys, got ", config::YamlKind(key)));
}
}  // namespace

namespace {

// A scenario file's scene.arm.urdf_file: PATH (relative to the file's folder) is read here and
// sent as scene.arm.urdf, the text: the server opens no client paths. Its size is checked before
// it is read, against the server's bound.
absl::Status InlineUrdfFile(YAML::Node& tree, const std::string& scenario_file) {
  if (!tree.IsMap()) return absl::OkStatus();  // (refused below, as not a mapping)
  const YAML::Node& view = tree;  // (a non-const operator[] would add the keys it looks up)
  // (A key the tree lacks gives an undefined node, which only IsDefined may be asked.)
  const YAML::Node scene = view["scene"];
  if (!scene.IsDefined() || !scene.IsMap()) return absl::OkStatus();
  const YAML::Node arm = scene["arm"];
  if (!arm.IsDefined() || !arm.IsMap() || !arm["urdf_file"].IsDefined()) return absl::OkStatus();
  const std::string where = absl::StrCat(scenario_file, ": scene.arm.urdf_file");
  if (!arm["urdf_file"].IsScalar() || arm["urdf_file"].Scalar().empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": expected a file's path, got ", config::YamlKind(arm["urdf_file"])));
  }
  if (arm["urdf"].IsDefined() || arm["model"].IsDefined()) {
    return absl::InvalidArgumentError(absl::StrCat(
        where, ": give one of scene.arm.urdf_file, scene.arm.urdf and scene.arm.model"));
  }
  std::filesystem::path path(arm["urdf_file"].Scalar());
  if (path.is_relative()) path = std::filesystem::path(scenario_file).parent_path() / path;
  std::error_code error;
  const std::uintmax_t bytes = std::filesystem::file_size(path, error);
  if (error) {
    return absl::NotFoundError(
        absl::StrCat(where, ": cannot read ", path.string(), ": ", error.message()));
  }
  if (bytes > scenes::kMaxUrdfBytes) {
    return absl::ResourceExhaustedError(absl::StrCat(where, ": ", path.string(), " is ", bytes,
                                                     " bytes, at most ", scenes::kMaxUrdfBytes));
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) {
    return absl::NotFoundError(absl::StrCat(where, ": cannot read ", path.string()));
  }
  YAML::Node writable = tree["scene"]["arm"];
  writable.remove("urdf_file");
  writable["urdf"] = text.str();
  return absl::OkStatus();
}

}  // namespace

std::string TreeSource(const RequestSpec& spec) {
  return spec.scenario_file.empty() ? "request" : spec.scenario_file;
}

absl::StatusOr<YAML::Node> BuildRequestTree(const RequestSpec& spec) {
  // One rule: a scenario file names its own preset (its `preset:` field) or is standalone, so
  // --scenario with --preset is refused rather than merged into a hybrid of both.
  if (!spec.scenario_file.empty() && !spec.preset.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--scenario and --preset both given: give one (a scenario file names its preset in its "
        "'preset:' field; to start ", spec.scenario_file, " from another preset, edit that field "
        "or --set preset=", spec.preset, ")"));
  }
  const bool have_tree = spec.scenario_tree.IsDefined() && !spec.scenario_tree.IsNull();
  if (spec.scenario_file.empty() && spec.preset.empty() && !have_tree) {
    return absl::InvalidArgumentError(
        "nothing to run: give --preset NAME (armbench list presets) or --scenario FILE "
        "(armbench show-preset NAME > FILE)");
  }
  YAML::Node tree;
  if (!spec.scenario_file.empty()) {
    auto loaded = LoadYamlFile(spec.scenario_file);
    if (!loaded.ok()) return loaded.status();
    tree = *loaded;
    if (absl::Status s = InlineUrdfFile(tree, spec.scenario_file); !s.ok()) return s;
  } else if (spec.scenario_tree.IsDefined() && !spec.scenario_tree.IsNull()) {
    tree = YAML::Clone(spec.scenario_tree);
  }
  if (tree.IsNull() || !tree.IsDefined()) tree = YAML::Node(YAML::NodeType::Map);
  if (!tree.IsMap()) {
    return absl::InvalidArgumentError(
        absl::StrCat(TreeSource(spec), ": expected a mapping of request fields (preset, scene, "
                                       "controller, faults, reference, options)"));
  }
  if (!spec.preset.empty()) tree["preset"] = spec.preset;
  if (!spec.controller.empty()) {
    if (auto status = CheckControllerName(spec.controller); !status.ok()) return status;
    const YAML::Node current = tree["controller"];
    if (!(current.IsMap() && current[spec.controller].IsDefined())) {
      YAML::Node controller(YAML::NodeType::Map);
      controller[spec.controller] = YAML::Node(YAML::NodeType::Map);
      tree["controller"] = controller;
    }
  }
  // --controller chooses the law; an override for another one is refused by name (rather than
  // as the proto's "oneof already set"), whether it comes from the file or from --set.
  if (!spec.controller.empty()) {
    const auto other = [&](const std::string& name) {
      return absl::InvalidArgumentError(absl::StrCat(
          "controller.", name, ": not the controller being run (", spec.controller, ")"));
    };
    const YAML::Node controllers = tree["controller"];
    if (controllers.IsMap()) {
      for (const auto& entry : controllers) {
        auto name = ControllerKey(entry.first, TreeSource(spec));
        if (!name.ok()) return name.status();
        if (*name != spec.controller) return other(*name);
      }
    }
    for (const std::string& flag : spec.sets) {
      auto set = ParseSetOverride(flag, "--set");
      if (!set.ok()) return set.status();
      if (set->path.size() >= 2 && set->path[0] == "controller" && set->path[1] != spec.controller) {
        return other(set->path[1]);
      }
    }
  }
  return tree;
}

absl::StatusOr<v1::SimulateRequest> ToSimulateRequest(const YAML::Node& tree,
                                                      const std::string& where,
                                                      const std::vector<std::string>& sets) {
  v1::SimulateRequest request;
  if (auto status = YamlToMessage(tree, &request, where); !status.ok()) return status;
  for (const std::string& set : sets) request.add_set(set);
  return request;
}

absl::StatusOr<std::vector<CompareEntry>> ParseCompareEntries(
    const std::vector<std::string>& entries) {
  std::vector<CompareEntry> parsed;
  std::map<std::string, int> seen;
  for (const std::string& raw : entries) {
    const std::vector<std::string> parts =
        absl::StrSplit(absl::StripAsciiWhitespace(raw), ':');
    CompareEntry entry;
    entry.controller = std::string(absl::StripAsciiWhitespace(parts.front()));
    if (entry.controller.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--controllers: empty entry '", raw, "' (expected NAME or NAME:PARAM=VALUE[:...])"));
    }
    if (auto status = CheckControllerName(entry.controller); !status.ok()) return status;
    std::string label = entry.controller;
    for (size_t i = 1; i < parts.size(); ++i) {
      const std::string param(absl::StripAsciiWhitespace(parts[i]));
      if (param.find('=') == std::string::npos || param.front() == '=') {
        return absl::InvalidArgumentError(absl::StrCat("--controllers '", raw, "': expected ",
                                                       entry.controller, ":PARAM=VALUE, got '",
                                                       param, "'"));
      }
      entry.params.push_back(param);
      absl::StrAppend(&label, ":", param);
    }
    // The same variant twice gets a numbered label, so each run is told apart.
    const int n = ++seen[label];
    entry.label = n == 1 ? label : absl::StrCat(label, "#", n);
    parsed.push_back(std::move(entry));
  }
  return parsed;
}

absl::StatusOr<v1::CompareRequest> ToCompareRequest(const YAML::Node& tree,
                                                    const std::vector<std::string>& controllers,
                                                    const std::string& where,
                                                    const std::vector<std::string>& sets) {
  if (controllers.empty()) {
    return absl::InvalidArgumentError("no controllers to compare (give --controllers a,b,...)");
  }
  auto entries = ParseCompareEntries(controllers);
  if (!entries.ok()) return entries.status();
  std::vector<std::string> names;
  for (const CompareEntry& e : *entries) names.push_back(e.controller);
  YAML::Node rest = YAML::Clone(tree);
  YAML::Node overrides;
  if (rest.IsMap() && rest["controller"].IsDefined()) {
    overrides = YAML::Clone(rest["controller"]);
    rest.remove("controller");
  }
  if (overrides.IsDefined() && !overrides.IsNull() && !overrides.IsMap()) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": controller: expected a mapping of controller names to overrides"));
  }
  if (overrides.IsMap()) {
    for (const auto& entry : overrides) {
      auto key = ControllerKey(entry.first, where);
      if (!key.ok()) return key.status();
      const std::string& name = *key;
      if (std::find(names.begin(), names.end(), name) == names.end()) {
        if (auto status = CheckControllerName(name); !status.ok()) {
          return absl::InvalidArgumentError(absl::StrCat(where, ": controller.", name, ": ",
                                                         status.message()));
        }
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": controller.", name, ": overrides for a controller that is not "
                         "compared (compared: ", absl::StrJoin(names, ", "), ")"));
      }
    }
  }
  v1::CompareRequest request;
  if (auto status = YamlToMessage(rest, &request, where); !status.ok()) return status;
  for (const CompareEntry& entry : *entries) {
    const std::string& name = entry.controller;
    // Parse {controller: {name: overrides}} as a SimulateRequest so errors read
    // "controller.proposed.k"; the entry's own PARAM=VALUE go on top of the file's.
    YAML::Node one(YAML::NodeType::Map);
    YAML::Node controller(YAML::NodeType::Map);
    controller[name] = overrides.IsMap() && overrides[name].IsDefined() && !overrides[name].IsNull()
                           ? YAML::Clone(overrides[name])
                           : YAML::Node(YAML::NodeType::Map);
    one["controller"] = controller;
    for (const std::string& param : entry.params) {
      auto set = ParseSetOverride(absl::StrCat("controller.", name, ".", param));
      if (!set.ok()) return set.status();
      if (auto status = ApplySetOverride(one, *set); !status.ok()) return status;
    }
    v1::SimulateRequest parsed;
    if (auto status = YamlToMessage(one, &parsed,
                                    entry.params.empty()
                                        ? where
                                        : absl::StrCat("--controllers '", entry.label, "'"));
        !status.ok()) {
      return status;
    }
    v1::ComparedRun* run = request.add_runs();
    run->set_label(entry.label);
    *run->mutable_controller() = parsed.controller();
  }
  for (const std::string& set : sets) request.add_set(set);
  return request;
}

absl::StatusOr<v1::SimulateRequest> SimulateRequestOf(const RequestSpec& spec) {
  auto tree = BuildRequestTree(spec);
  if (!tree.ok()) return tree.status();
  return ToSimulateRequest(*tree, TreeSource(spec), spec.sets);
}

absl::StatusOr<v1::CompareRequest> CompareRequestOf(const RequestSpec& spec,
                                                    const std::vector<std::string>& controllers,
                                                    const std::string& where) {
  auto tree = BuildRequestTree(spec);
  if (!tree.ok()) return tree.status();
  return ToCompareRequest(*tree, controllers, where.empty() ? TreeSource(spec) : where, spec.sets);
}

void ApplySampleRate(double rate_hz, double dt, v1::RunOptions* options) {
  if (rate_hz <= 0 || options->has_decimation() || !(dt > 0)) return;
  const double steps = std::floor(1.0 / (rate_hz * dt) + 0.5);
  options->set_decimation(static_cast<int>(std::clamp(steps, 1.0, 1e9)));
}

}  // namespace armbench::client
