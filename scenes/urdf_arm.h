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
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "scenes/chain.h"
#include "scenes/model_catalogue.h"
#include "scenes/specs.h"

namespace armbench::scenes {

// ---- Intake bounds --------------------------------------------------------------------------
// A URDF is bounded before it is parsed: its size first (RESOURCE_EXHAUSTED), then, by the linear
// pre-scan of scenes/urdf_scan.h, its shape (INVALID_ARGUMENT "urdf: line N: …"), so that any text
// within them costs milliseconds to accept or refuse (bench/urdf_intake_bench.cc). Each is many
// times what real robots need: the bundled Panda and UR5 are 5.5 KB, under 90 XML nodes, 4 levels
// deep, at most 6 attributes of at most 3 entries; a ROS URDF with visuals, collisions,
// transmissions and Gazebo tags has some 35 nodes per link (10,000 nodes: ~280 links).

/// Largest URDF accepted [bytes], checked before parsing (RESOURCE_EXHAUSTED beyond).
inline constexpr std::size_t kMaxUrdfBytes = std::size_t{1} << 20;
/// Deepest nesting of elements (TinyXML recurses once per level: 40,000 overflowed a stack).
inline constexpr int kMaxUrdfDepth = 64;
/// Most XML nodes (elements, text runs, comments, CDATA sections, declarations: TinyXML
/// allocates each, and urdfdom parses every number of every element it reads).
inline constexpr int kMaxUrdfNodes = 10'000;
/// Most attributes on one element (TinyXML finds each by a linear search: quadratic).
inline constexpr int kMaxUrdfAttributes = 32;
/// Most attributes in all (TinyXML allocates each: ~0.6 µs apiece).
inline constexpr int kMaxUrdfAllAttributes = 20'000;
/// Most space-separated entries in one attribute value (a URDF vector has 3 or 4; urdfdom
/// parses every entry, ~1 µs each, before it counts them).
inline constexpr int kMaxUrdfValueEntries = 8;
/// Most joints (of any type) a URDF may declare (counted by the pre-scan, before urdfdom parses
/// them).
inline constexpr int kMaxUrdfJoints = 64;

/// The chain of a URDF (base pose and gravity left at their defaults), or an error naming the
/// element, with the message starting "urdf: ": RESOURCE_EXHAUSTED for more than kMaxUrdfBytes;
/// INVALID_ARGUMENT for a text over the bounds above ("urdf: line N: …"), malformed XML (with
/// its line), a kinematic loop (the link reached twice), a branching tree (the link with two
/// children), a missing, unreadable (saying what it got: "abc", "nan"), zero or negative mass or
/// inertia, an inertia that is not positive definite or breaks the triangle inequality, floating
/// or planar joints, more than kMaxUrdfJoints joints. The text is parsed once (urdfdom), after the
/// pre-scan; malformed XML is located by a second, bounded, pass only when urdfdom refused it.
absl::StatusOr<Chain> ChainFromUrdf(std::string_view urdf);

/// A URDF text's chain, parsed on first use and then kept: an ArmSpec carries one
/// (ArmSpec::parsed_urdf), so that every copy of a request's arm (Compare's and Stability's runs,
/// a Sweep's points with the same text, the checks before a run and the plant it builds) parses
/// the text once, on the first build (after admission). Thread-safe.
class ParsedUrdf {
 public:
  /// Keeps a copy of `urdf`; parses nothing yet.
  explicit ParsedUrdf(std::string_view urdf) : urdf_(urdf) {}
  /// True when this was made for exactly `urdf`.
  bool Describes(std::string_view urdf) const { return urdf == urdf_; }
  /// The text (this object's copy).
  std::string_view text() const { return urdf_; }
  /// ChainFromUrdf of the text, computed by the first call.
  const absl::StatusOr<Chain>& chain() const;

 private:
  const std::string urdf_;
  mutable std::once_flag parsed_;
  mutable absl::StatusOr<Chain> chain_;
};

/// Gives `spec` a ParsedUrdf of its `urdf` when it has a URDF text and no ParsedUrdf of that
/// text yet (a copy made before the text changed keeps none that would lie).
void ShareUrdfParse(ArmSpec* spec);

/// A bundled model's chain, parsed once per process.
const absl::StatusOr<Chain>& BundledChain(const BundledModel& model);

/// The chain an arm spec describes: its `model` (a bundled URDF), its `urdf` (through its
/// ParsedUrdf when it has one for that text), or its `links`, placed at
/// base_position/base_orientation under `gravity`. Errors name the spec's field
/// ("links[1].mass: …", "urdf: …", "model: …"), to be prefixed with the spec's path.
absl::StatusOr<Chain> BuildChain(const ArmSpec& spec);

}  // namespace armbench::scenes
