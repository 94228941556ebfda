#pragma once
// The server's presets, fetched on first use and reused for the rest of a command: one
// ListPresets call however many times the command asks.

#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "client/connection.h"
#include "client/runner.h"

namespace armbench::client {

class PresetCatalog {
 public:
  explicit PresetCatalog(Connection& connection) : connection_(connection) {}

  /// Every preset (the call's error, if it failed: asked again, it is not retried).
  absl::StatusOr<const v1::ListPresetsResponse*> All();

  /// The preset, or INVALID_ARGUMENT naming the known ones.
  absl::StatusOr<const v1::Preset*> Find(const std::string& name);

  /// The preset `run` started from; null for a standalone scenario (or when it is not found).
  const v1::Preset* OfRun(const RunRecord& run);

 private:
  absl::StatusOr<v1::ListPresetsResponse> Fetch();

  Connection& connection_;
  std::optional<absl::StatusOr<v1::ListPresetsResponse>> fetched_;
};

}  // namespace armbench::client
