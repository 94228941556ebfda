#pragma once
// The URDF side of the request (scene.arm.urdf, .model, .saturate_at_effort_limits) and the
// model catalogue (ListModels): kept apart from translate.cc's binding tables.

#include <map>
#include <memory>
#include <string_view>

#include "absl/status/status.h"
#include "armbench/v1/armbench.pb.h"
#include "scenes/specs.h"
#include "scenes/urdf_arm.h"

namespace armbench::config {

/// Applies the request arm's choice of description onto the preset's: one of links, urdf and
/// model replaces the others (links themselves are applied by the binding table); several at
/// once: INVALID_ARGUMENT; a URDF over 1 MiB: RESOURCE_EXHAUSTED (before anything is copied).
/// A URDF text gets its scenes::ParsedUrdf: it is parsed on its first build (after admission),
/// once for every copy of the spec.
absl::Status ApplyArmDescription(const v1::ArmSpec& arm, scenes::ArmSpec* spec);

/// The URDF parses of one call: the specs given the same text share one (a Sweep's points, each
/// resolved from a request of its own, parse their common URDF once).
class UrdfParses {
 public:
  /// Gives `spec` the parse of its URDF text shared by every spec given that text before.
  void Share(scenes::ArmSpec* spec);

 private:
  std::map<std::string_view, std::shared_ptr<const scenes::ParsedUrdf>> parses_;
};

/// Writes the spec's urdf, model and saturate_at_effort_limits into `out`.
void ExportArmDescription(const scenes::ArmSpec& spec, v1::ArmSpec* out);

/// Every bundled model with its joints (parsed from the compiled-in URDF).
v1::ListModelsResponse DescribeModels();

}  // namespace armbench::config
