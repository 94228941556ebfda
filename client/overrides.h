#pragma once
// `--set PATH=VALUE` overrides, applied to the request's YAML/JSON tree before it is parsed into
// the proto (so a path that names no field fails with the field named, like a scenario file).
//
//   --set controller.proposed.k=50            a scalar
//   --set scene.q0=[0.1,0.2,0.3]              any YAML value (flow style)
//   --set faults.actuators.0.segments.1.rho=0.5   list elements by index (or actuators[0])
//   --set options.duration=                   an empty value removes the field (unset)
//
// A path into a list the request does not give (faults.actuators.1.segments.0.rho with only a
// preset) starts from the preset's list, so only the addressed element changes.

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace armbench::client {

struct SetOverride {
  std::vector<std::string> path;  ///< "controller", "proposed", "k"; indices as decimal text
  std::string value_text;         ///< the text after '='
  YAML::Node value;               ///< the value parsed as YAML; Null for an empty value
};

/// Parses "PATH=VALUE"; errors name the flag.
absl::StatusOr<SetOverride> ParseSetOverride(const std::string& flag);

/// Applies one override to `root` (a mapping, created when null). Intermediate mappings are
/// created as needed; a list index may address an element or append one past the end. `base`
/// (may be null) is the preset's resolved request: a list that the path indexes into and that
/// `root` lacks starts as a copy of the preset's (a non-empty list replaces the preset's whole).
absl::Status ApplySetOverride(YAML::Node& root, const SetOverride& set,
                              const YAML::Node& base = YAML::Node());

/// True when the path indexes into a list.
bool IndexesIntoList(const SetOverride& set);

/// The dotted path with indices, for messages ("faults.actuators.0.rho").
std::string JoinPath(const std::vector<std::string>& path);

}  // namespace armbench::client
