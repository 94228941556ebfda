#pragma once
// The preset catalogue: the paper's studies and the URDF arms as Scenario values, each with its
// tunings of the laws (the parameters a preset runs a law with where they differ from the law's
// library defaults). The controller registry knows no preset: the tunings live here, with the
// scenes they were tuned on.

#include <span>
#include <string_view>

#include "absl/status/statusor.h"
#include "base/field_path.h"
#include "controllers/registry.h"
#include "scenarios/scenario.h"

namespace armbench::scenarios {

/// "paper-arm3" (Section V-B, Table I), "paper-mimo2" (Section IV-B, b = +1),
/// "paper-mimo2-reversed" (b = −1), "panda7-faults", "ur5-faults".
std::span<const Scenario> Presets();
absl::StatusOr<Scenario> FindPreset(std::string_view name);

/// The laws `preset` tunes, each with its parameters; empty for an empty or unknown name.
std::span<const controllers::ControllerConfig> PresetTunings(std::string_view preset);

/// `row`'s parameters in `preset`: the preset's tuning of the law, or the law's library defaults
/// when the preset does not tune it (or `preset` is empty or names no preset).
const controllers::Params& Tuning(const controllers::ControllerRow& row, std::string_view preset);

/// The default law (the registry's first row) with `preset`'s tuning of it.
controllers::ControllerConfig DefaultController(std::string_view preset);

/// The law `name` with `preset`'s tuning of it; an unknown name as controllers::FindController.
absl::StatusOr<controllers::ControllerConfig> TunedController(std::string_view name,
                                                              std::string_view preset,
                                                              const base::FieldPath& path = {});

}  // namespace armbench::scenarios
