#pragma once
// How a preset declares its named parameters and binds fields to them (SimulateRequest.params
// and .bindings): the binding's expression is the one place a parameter-driven value is written.

#include <string>

#include "scenarios/scenario.h"

namespace armbench::scenarios {

/// Declares the parameter `name` of `s` with its default `value`; returns `value`.
double DeclareParam(Scenario& s, const std::string& name, double value);

/// Binds the field at `path` (the --set syntax from the scenario's root,
/// "faults.actuator_faults.0.t_end") to `expression` over the params of `s`, and returns its value
/// now, for the field (a request that sets a parameter gets the field recomputed,
/// config/translate.h). NaN when the expression does not compile (the presets' tests catch it).
double BindField(Scenario& s, const std::string& path, const std::string& expression);

}  // namespace armbench::scenarios
