#pragma once
// The preset catalogue: the paper's studies as Scenario values.

#include <span>
#include <string_view>

#include "absl/status/statusor.h"
#include "scenes/scenario.h"

namespace armbench::scenes {

/// "paper-arm3" (Section V-B, Table I), "paper-mimo2" (Section IV-B, b = +1),
/// "paper-mimo2-reversed" (b = −1).
std::span<const Scenario> Presets();
absl::StatusOr<Scenario> FindPreset(std::string_view name);

}  // namespace armbench::scenes
