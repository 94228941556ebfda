#pragma once
// Building a request: a scenario file (or a suite's tree), then --preset and --controller,
// applied on the YAML tree; then one parse into the proto. The --set overrides travel in the
// request's `set` field: the server applies them (config/overrides.h), for every client alike.

#include <yaml-cpp/yaml.h>

#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

struct RequestSpec {
  std::string scenario_file;       ///< --scenario FILE.yaml; empty: none
  YAML::Node scenario_tree;        ///< used when scenario_file is empty (suites)
  std::string preset;              ///< --preset; empty: the file's
  std::string controller;          ///< --controller (run only); empty: the file's or the preset's
  std::vector<std::string> sets;   ///< --set PATH=VALUE, in order
};

/// The controller names of the proto's Controller oneof.
std::vector<std::string> ControllerNames();
/// OK when `name` is one of them; else an error listing them.
absl::Status CheckControllerName(const std::string& name);

/// The request tree: the file (or tree), then preset and controller.
absl::StatusOr<YAML::Node> BuildRequestTree(const RequestSpec& spec);

/// Where errors in the tree are reported from ("scenario.yaml" or "request").
std::string TreeSource(const RequestSpec& spec);

/// `sets` (PATH=VALUE) go into the request's `set` field.
absl::StatusOr<v1::SimulateRequest> ToSimulateRequest(const YAML::Node& tree,
                                                      const std::string& where,
                                                      const std::vector<std::string>& sets = {});

/// One `--controllers` entry: NAME or NAME:PARAM=VALUE[:PARAM=VALUE...] (spaces around the
/// parts are ignored), e.g. "proposed:k=50". Its label is the entry without spaces; the same
/// entry a second time is labelled "proposed#2", a third "proposed#3".
struct CompareEntry {
  std::string controller;
  std::vector<std::string> params;  ///< "k=50"
  std::string label;
};
absl::StatusOr<std::vector<CompareEntry>> ParseCompareEntries(
    const std::vector<std::string>& entries);

/// A Compare request from a Simulate-shaped tree: `controller` may hold overrides for several
/// of the controllers ({proposed: {k: 50}, song_huang: {}}), applied to every run of that
/// controller; one run per entry of `controllers` (see CompareEntry), labelled by it.
absl::StatusOr<v1::CompareRequest> ToCompareRequest(const YAML::Node& tree,
                                                    const std::vector<std::string>& controllers,
                                                    const std::string& where,
                                                    const std::vector<std::string>& sets = {});

/// The Simulate request `spec` describes: its tree (BuildRequestTree), parsed with errors
/// reported from TreeSource(spec), `spec.sets` in its `set` field.
absl::StatusOr<v1::SimulateRequest> SimulateRequestOf(const RequestSpec& spec);

/// The Compare request of `spec` with a run per entry of `controllers` (ToCompareRequest); errors
/// are reported from `where` (empty: TreeSource(spec)).
absl::StatusOr<v1::CompareRequest> CompareRequestOf(const RequestSpec& spec,
                                                    const std::vector<std::string>& controllers,
                                                    const std::string& where = "");

/// Sets options.decimation so that samples are recorded at about `rate_hz` (at least every
/// step), unless the request sets it or rate_hz <= 0. `dt` is the request's physics step.
void ApplySampleRate(double rate_hz, double dt, v1::RunOptions* options);

}  // namespace armbench::client
