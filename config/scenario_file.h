#pragma once
// Scenario files: the proto request written in YAML. A YAML tree is turned into protobuf's JSON
// mapping and parsed by protobuf itself (JsonStringToMessage), so the proto is the one schema.
// Before that, the tree is checked against the message descriptor so that a field that does not
// exist is reported by its full path ("controller.proposed.kk: no such field ...").

#include <google/protobuf/message.h>
#include <yaml-cpp/yaml.h>

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace armbench::config {

/// Parses YAML text (a scenario file or a suite). `where` names the source in errors
/// ("scenario.yaml:3:7: ..."). A mapping that gives a key twice is an error at the second one
/// ("scenario.yaml:4:1: duplicate key 'preset' (first at 1:1)"), never last-one-wins.
absl::StatusOr<YAML::Node> ParseYaml(const std::string& text, const std::string& where);

/// What a node is, for errors: "a mapping", "a list", "'text'" or "nothing".
std::string YamlKind(const YAML::Node& node);

/// Reads and parses a YAML file.
absl::StatusOr<YAML::Node> LoadYamlFile(const std::string& path);

/// Fills `message` from the YAML mapping `tree` through protobuf's JSON mapping. Field names are
/// the proto names (snake_case; the JSON camelCase names are accepted too); enums take their
/// full name ("POLARITY_NEGATIVE") or its lower-case suffix ("negative"); null leaves a field
/// unset. Errors name the field path, prefixed by `where`.
absl::Status YamlToMessage(const YAML::Node& tree, google::protobuf::Message* message,
                           const std::string& where);

/// The message as a YAML tree (proto field names, enums by full name, numeric lists in flow
/// style), via protobuf's JSON mapping.
absl::StatusOr<YAML::Node> MessageToYaml(const google::protobuf::Message& message);

/// The message as YAML text, with optional leading comment lines.
absl::StatusOr<std::string> MessageToYamlText(const google::protobuf::Message& message,
                                              const std::string& comment = {});

/// The message as JSON text (proto field names), for summary files.
absl::StatusOr<std::string> MessageToJson(const google::protobuf::Message& message,
                                          bool pretty = true);

}  // namespace armbench::config
