#pragma once
// The fault classes beyond the paper's (af) as presets on paper-arm3 (issue 22): a stuck joint,
// a floating actuator, a hard-over, a delay, sensor noise, a sensor bias. Each keeps the paper's
// PLOE + bias faults and adds its class at the paper's jump time, its severity-dependent values
// computed in one function of a severity s (1 mild, 2 severe), which a scenario parameter can
// drive.

#include <span>
#include <string_view>

#include "scenarios/scenario.h"

namespace armbench::scenarios {

struct FaultClassPreset {
  std::string_view name;         ///< the preset's name ("paper-arm3-stuck")
  std::string_view description;  ///< one line
  /// Adds the class's faults to paper-arm3's scenario at `severity` (1 mild, 2 severe; > 0).
  void (*apply)(Scenario& paper_arm3, double severity);
};

/// The classes, in the fault matrix's order.
std::span<const FaultClassPreset> FaultClassPresets();

/// The severity the presets are built with (mild).
inline constexpr double kDefaultSeverity = 1.0;

}  // namespace armbench::scenarios
