#pragma once
// What a recorded quantity is: its width, its unit in terms of the plant's quantities, and for a
// controller's own signals whether it is an adaptive state and what role it plays in the law.
// The closed loop's signal table (sim/signals.h) and every law's declaration
// (Controller::states()) use these types, so a law's states reach the stream, the CSV, the
// figures, the metrics and the divergence diagnosis from its declaration alone.

#include <span>
#include <string_view>

namespace armbench::controllers {

/// A unit as powers of the plant's position unit (rad for a revolute arm, none for the paper's
/// analytic MIMO plant), its input unit (N·m, none) and the second. The plant names its units
/// (scenes::Plant::units()); sim::FormatUnit() writes the result ("rad/s", "N²·m²·s", "1/s").
struct Dimension {
  int position{0};  ///< power of the position unit of q
  int input{0};     ///< power of the unit of u
  int time{0};      ///< power of the second
};

/// How many values a signal has per sample.
enum class Width {
  kScalar,    ///< one value
  kPerJoint,  ///< m values, one per joint (or plant input)
};

/// What a law's signal is; decides which metrics are derived from it.
enum class StateKind {
  /// A state the law integrates (ζ, θ̂): recorded, and summarised by the metrics max_<name> and
  /// final_<name>.
  kAdaptive,
  /// A function of the states and the measurements at t (ħ(ζ), s): recorded only.
  kDerived,
};

/// What part a law's signal plays in the law, for readers that reason about a law without knowing
/// it by name (the divergence diagnosis, sim/divergence.h). A law declares at most one signal of
/// each role but kNone.
enum class StateRole {
  kNone,              ///< none the readers use
  kSlidingVariable,   ///< the filtered error the law is proportional to, s (per joint) (z)
  kNussbaumArgument,  ///< ζ, the argument of the Nussbaum function (scalar) (fa2)
  kNussbaumGain,      ///< ħ(ζ), whose sign is the law's guess of the control direction (scalar)
  kAdaptiveGain,      ///< an estimated bound the robust term scales with, θ̂ (scalar) (fa2)
};

/// One signal a law declares. Names are lower snake case and unique in a run's signal list.
struct StateInfo {
  std::string_view name;  ///< "zeta"
  Width width;
  Dimension unit;
  StateKind kind;
  std::string_view doc;  ///< one line, with the paper's symbol and equation tag
  StateRole role{StateRole::kNone};
};

/// The values a per-sample buffer needs for `states` with m joints.
inline int StatesWidth(std::span<const StateInfo> states, int m) {
  int width = 0;
  for (const StateInfo& s : states) width += s.width == Width::kScalar ? 1 : m;
  return width;
}

}  // namespace armbench::controllers
