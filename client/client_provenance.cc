#include "client/client_provenance.h"

#include <google/protobuf/util/json_util.h>

#include "config/scenario_file.h"
#include "store/provenance.h"

namespace armbench::client {

v1::RunProvenance ClientProvenance(const std::string& command_line) {
  v1::RunProvenance p = store::BuildProvenance();
  p.set_start_time(store::IsoTimeUtc(absl::Now()));
  p.set_command_line(command_line);
  return p;
}

absl::StatusOr<google::protobuf::Value> ProvenanceValue(const v1::RunProvenance& provenance) {
  auto json = config::MessageToJson(provenance, /*pretty=*/false);
  if (!json.ok()) return json.status();
  google::protobuf::Value value;
  if (!google::protobuf::util::JsonStringToMessage(*json, &value).ok()) {
    return absl::InternalError("cannot convert the provenance to JSON");
  }
  return value;
}

}  // namespace armbench::client
