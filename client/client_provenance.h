#pragma once
// Provenance in the CLI's outputs: a run's comes from its server (RunHeader.provenance); what a
// file about many runs (study.json, a suite's summary.json) says is the CLI's own.

#include <google/protobuf/struct.pb.h>

#include <string>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

/// This binary's build and machine (store::BuildProvenance), now, and `command_line`.
v1::RunProvenance ClientProvenance(const std::string& command_line);

/// The provenance as a JSON value (proto field names), for a google.protobuf.Struct.
absl::StatusOr<google::protobuf::Value> ProvenanceValue(const v1::RunProvenance& provenance);

}  // namespace armbench::client
