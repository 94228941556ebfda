#pragma once
// URDF arms: a robot description (XML text) parsed with urdfdom into a serial Chain that the
// Bullet plant and the Newton–Euler model are built from.
//
// Supported: one serial chain of revolute, continuous and prismatic joints from the root link;
// fixed joints merge their child link's mass and inertia into the moving body they hang from
// (links fixed to the root belong to the fixed base and are ignored). Joint origins (xyz, rpy),
// axes, inertial origins and rotations are used as written (the inertia tensor is rotated into
// the link frame, never diagonalised by approximation). <dynamics> damping and friction become
// joint losses −d·q̇ − f·sgn(q̇); <limit> is reported (ChainLink) and the effort limits become
// a saturation only when ArmSpec::saturate_at_effort_limits asks. Visuals, collisions and meshes
// are ignored: the arm has no contact, not even with itself.

#include <cstddef>
#include <string_view>

#include "absl/status/statusor.h"
#include "scenes/chain.h"
#include "scenes/scenario.h"

namespace armbench::scenes {

/// Largest URDF accepted [bytes], checked before parsing (RESOURCE_EXHAUSTED beyond).
inline constexpr std::size_t kMaxUrdfBytes = std::size_t{1} << 20;
/// Most joints (of any type) a URDF may declare.
inline constexpr int kMaxUrdfJoints = 64;

/// The chain of a URDF (base pose and gravity left at their defaults), or an error naming the
/// element, with the message starting "urdf: ": INVALID_ARGUMENT for malformed XML (with its
/// line), a branching tree (the link with two children), a missing, zero or negative mass, an
/// inertia that is not positive definite or breaks the triangle inequality, floating or planar
/// joints, more than kMaxUrdfJoints joints; RESOURCE_EXHAUSTED for more than kMaxUrdfBytes.
absl::StatusOr<Chain> ChainFromUrdf(std::string_view urdf);

/// The chain an arm spec describes: its `model` (a bundled URDF), its `urdf`, or its `links`,
/// placed at base_position/base_orientation under `gravity`. Errors name the spec's field
/// ("links[1].mass: …", "urdf: …", "model: …"), to be prefixed with the spec's path.
absl::StatusOr<Chain> BuildChain(const ArmSpec& spec);

}  // namespace armbench::scenes
