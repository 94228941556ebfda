#pragma once

#include <memory>

#include "absl/status/statusor.h"
#include "base/field_path.h"
#include "scenes/plant.h"
#include "scenes/specs.h"

namespace armbench::scenes {

/// Dimension of a scene (joint count), or an error naming the bad field under `path`.
absl::StatusOr<int> SceneDof(const SceneSpec& spec,
                             const base::FieldPath& path = base::FieldPath().Field("scene"));

/// Check of the scene's payload events, errors naming the field under `path`
/// ("scene.payloads[0].mass: must be > 0, got 0"): an arm scene, times ≥ 0 in order, a mass > 0,
/// a finite COM, a positive-definite inertia.
absl::Status ValidatePayloads(const SceneSpec& spec,
                              const base::FieldPath& path = base::FieldPath().Field("scene"));

/// Builds the plant of a scene (its payload events checked) and resets it to (q0, q̇0). Errors
/// name the fields under `path`.
absl::StatusOr<std::unique_ptr<Plant>> CreatePlant(
    const SceneSpec& spec, const base::FieldPath& path = base::FieldPath().Field("scene"));

/// With scene.arm.saturate_at_effort_limits set, faults' saturation becomes the URDF's effort
/// limits (|u_a,i| ≤ effort_i); else faults is unchanged. Errors name the field.
absl::Status ApplyEffortLimits(const SceneSpec& spec, FaultScenarioSpec* faults);

}  // namespace armbench::scenes
