#pragma once
// The fault classes beyond the paper's (af) as presets on paper-arm3 (issue 22): a stuck joint,
// a floating actuator, a hard-over, a delay, sensor noise, a sensor bias. Each keeps the paper's
// PLOE + bias faults and adds its class at the paper's jump time t_fault, its severity-dependent
// values written once, as bindings over the scenario parameters `severity` (1 mild, 2 severe) and
// `t_fault`.

#include <span>
#include <string_view>

#include "scenarios/scenario.h"

namespace armbench::scenarios {

struct FaultClassPreset {
  std::string_view name;         ///< the preset's name ("paper-arm3-stuck")
  std::string_view description;  ///< one line
  /// Adds the class's faults to paper-arm3's scenario, which declares `t_fault` and `severity`,
  /// bound to them.
  void (*apply)(Scenario& paper_arm3);
};

/// The classes, in the fault matrix's order.
std::span<const FaultClassPreset> FaultClassPresets();

/// The severity the presets are built with (mild).
inline constexpr double kDefaultSeverity = 1.0;

}  // namespace armbench::scenarios
