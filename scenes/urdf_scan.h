#pragma once
// The pre-scan of a URDF text: one linear pass before TinyXML (inside urdfdom) sees it, which
// refuses a text over the intake bounds of urdf_arm.h (nesting depth, XML nodes, attributes per
// element and in all, entries per attribute value) with the line where it broke one. TinyXML 2.6.2 recurses
// once per nesting level (40,000 levels overflowed a handler's stack), finds an attribute by a
// linear search (60,000 attributes on one element cost 97 s), and urdfdom reads every entry of a
// vector attribute with a std::stringstream (~0.7 µs each) before it counts them.
//
// It is a scanner, not a parser: it builds nothing, and it follows TinyXML's own rules for
// where each construct ends (comments, CDATA, <?xml …?>, <!DOCTYPE …> and other unknown markup,
// quoted attribute values holding '>' or '<', entities, UTF-8 multi-byte characters in UTF-8
// documents), so that what it counts is what TinyXML builds. Where TinyXML would stop with an
// error the scan stops too and accepts: TinyXML then reports the error (with its line). A text
// that ends inside a comment, CDATA section, quoted value or XML declaration is refused with its
// own line (TinyXML reports line 0 or, at the top level, no error at all); one that TinyXML 2.6.2
// would read past the end of (a UTF-8 character cut off by the end) or on past a NUL byte, too.
//
// It also notes each <joint>'s parent and child link (of the first <robot>, as urdfdom reads
// them), so that a kinematic loop is refused before urdfdom builds it (urdfdom 3.0.1 links a loop
// into a shared_ptr cycle, which it leaks when it then finds no root).

#include <array>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace armbench::scenes {

/// One <joint> of the first <robot>: its first <parent>'s and first <child>'s `link` attribute
/// as written in the text (a view into it; empty when absent).
struct ScannedJoint {
  std::string_view parent;
  std::string_view child;
  int line{0};  ///< the <joint>'s line, 1-based
};

struct UrdfScan {
  std::vector<ScannedJoint> joints;
  /// Some parent or child link name holds '&' (an entity): `joints` has it as written, not as
  /// TinyXML decodes it.
  bool link_names_have_entities{false};
  /// How many of each element of kIgnoredUrdfElements the text holds, anywhere in it (in that
  /// table's order).
  std::array<int, 5> ignored_counts{};
};

/// Elements of a URDF that the simulation reads past: geometry (no contact, no rendering) and the
/// drive train and simulator tags (the actuators are ideal joint torques). A run names them in one
/// warning, so that nobody takes their effect for granted.
inline constexpr std::array<std::string_view, 5> kIgnoredUrdfElements = {
    "visual", "collision", "mesh", "transmission", "gazebo"};

/// The pre-scan of `urdf` (at most kMaxUrdfBytes, checked by the caller): the joints it noted, or
/// INVALID_ARGUMENT "urdf: line N: …" naming the bound (kMaxUrdfDepth, kMaxUrdfNodes,
/// kMaxUrdfAttributes, kMaxUrdfAllAttributes, kMaxUrdfValueEntries of urdf_arm.h) or the
/// construct the text ends inside of. Linear in the text's length.
absl::StatusOr<UrdfScan> ScanUrdf(std::string_view urdf);

}  // namespace armbench::scenes
