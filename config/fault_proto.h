#pragma once
// The stage faults (scenes/fault_kinds.h) ↔ the proto's ActuatorFault / SensorFault. One
// translation for every kind: the `kind` oneof's field names the table row and the row's
// parameters name the fields of its message, so a new kind needs no code here; a field the row
// does not name (or the reverse) is an INTERNAL error, and a test iterates the table
// (tests/config/fault_proto_test.cc).

#include <vector>

#include "absl/status/status.h"
#include "armbench/v1/armbench.pb.h"
#include "base/field_path.h"
#include "scenes/specs.h"

namespace armbench::config {

/// in → out, replacing it; errors name `path`[i] and the field.
absl::Status ApplyActuatorFaults(
    const google::protobuf::RepeatedPtrField<v1::ActuatorFault>& in, const base::FieldPath& path,
    std::vector<scenes::StageFault>& out);
absl::Status ApplySensorFaults(const google::protobuf::RepeatedPtrField<v1::SensorFault>& in,
                               const base::FieldPath& path, std::vector<scenes::StageFault>& out);

/// The reverse, for the RunHeader's resolved request and replays.
void ActuatorFaultsToProto(const std::vector<scenes::StageFault>& in,
                           google::protobuf::RepeatedPtrField<v1::ActuatorFault>* out);
void SensorFaultsToProto(const std::vector<scenes::StageFault>& in,
                         google::protobuf::RepeatedPtrField<v1::SensorFault>* out);

}  // namespace armbench::config
