#pragma once
// "PATH=VALUE" overrides (a request's `set` field; the CLI's --set), applied by the server to
// the request's YAML/JSON tree, which is then parsed back into the proto (so a path that names no
// field fails with the field named, like a scenario file). One implementation for the CLI,
// Python and grpcurl.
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
#include "armbench/v1/armbench.pb.h"

namespace armbench::config {

struct SetOverride {
  std::string label;              ///< how errors name it ("set[2]")
  std::vector<std::string> path;  ///< "controller", "proposed", "k"; indices as decimal text
  std::string value_text;         ///< the text after '='
  YAML::Node value;               ///< the value parsed as YAML; Null for an empty value
};

/// Parses "PATH=VALUE"; errors start with `label`.
absl::StatusOr<SetOverride> ParseSetOverride(const std::string& flag,
                                             const std::string& label = "set");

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

/// Entries of one request's `set` (a failing request is replayed entry by entry to name the
/// entry at fault, so the count bounds that work).
inline constexpr int kMaxSetEntries = 64;

/// Applies the request's `set` entries in order onto the rest of it, then clears them. A path
/// indexing into a list the request lacks starts from the request's preset's list. In a Compare,
/// `controller.NAME.…` applies to every run comparing NAME. Errors (INVALID_ARGUMENT) start with
/// "set[i]: " and name the path; more than kMaxSetEntries is RESOURCE_EXHAUSTED.
absl::Status ApplySets(v1::SimulateRequest* request);
absl::Status ApplySets(v1::CompareRequest* request);
absl::Status ApplySets(v1::ControlStart* request);
absl::Status ApplySets(v1::StabilityRequest* request);

}  // namespace armbench::config
