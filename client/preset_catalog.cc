#include "client/preset_catalog.h"

#include <chrono>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace armbench::client {

absl::StatusOr<const v1::ListPresetsResponse*> PresetCatalog::All() {
  if (!fetched_) fetched_ = Fetch();
  if (!fetched_->ok()) return fetched_->status();
  return &**fetched_;
}

absl::StatusOr<const v1::Preset*> PresetCatalog::Find(const std::string& name) {
  auto all = All();
  if (!all.ok()) return all.status();
  std::vector<std::string> names;
  for (const v1::Preset& preset : (*all)->presets()) {
    if (preset.name() == name) return &preset;
    names.push_back(preset.name());
  }
  return absl::InvalidArgumentError(absl::StrCat("unknown preset '", name, "' (known: ",
                                                 absl::StrJoin(names, ", "), ")"));
}

const v1::Preset* PresetCatalog::OfRun(const RunRecord& run) {
  const std::string& name = run.header.scenario().preset();
  if (name.empty()) return nullptr;
  auto found = Find(name);
  return found.ok() ? *found : nullptr;
}

absl::StatusOr<v1::ListPresetsResponse> PresetCatalog::Fetch() {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  v1::ListPresetsResponse response;
  const grpc::Status status =
      connection_.stub().ListPresets(&context, v1::ListPresetsRequest(), &response);
  if (!status.ok()) return RpcError(status, connection_.target());
  return response;
}

}  // namespace armbench::client
