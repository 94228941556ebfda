#pragma once
// Every controller's parameters in one place, so a scenario can carry a set of them.

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "controllers/pd.h"
#include "controllers/proposed.h"
#include "controllers/proposed_known.h"

namespace armbench::controllers {

/// open_loop: u_i(t) = expression i (muparser syntax, variables t, q1.., dq1..); empty: zero.
struct OpenLoopParams {
  std::vector<std::string> torque;  ///< one expression per joint, or empty for zero torque
};

enum class ControllerKind { kProposed, kProposedKnown, kSongHuang, kPd, kComputedTorque, kOpenLoop };

/// "proposed", "proposed_known", "song_huang", "pd", "computed_torque", "open_loop".
std::string_view ControllerName(ControllerKind kind);
absl::StatusOr<ControllerKind> ParseControllerKind(std::string_view name);
inline constexpr ControllerKind kAllControllers[] = {
    ControllerKind::kProposed, ControllerKind::kProposedKnown, ControllerKind::kSongHuang,
    ControllerKind::kPd,       ControllerKind::kComputedTorque, ControllerKind::kOpenLoop};

/// One parameter set per controller; a scenario (preset) tunes each for its plant.
struct ControllerSet {
  ProposedParams proposed{};
  ProposedKnownParams proposed_known{};
  ProposedKnownParams song_huang{SongHuangDefaults()};
  PdParams pd{};
  ComputedTorqueParams computed_torque{};
  OpenLoopParams open_loop{};
};

}  // namespace armbench::controllers
