#include "controllers/config.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "controllers/param_check.h"

namespace armbench::controllers {

std::string_view ControllerName(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kProposed:
      return "proposed";
    case ControllerKind::kProposedKnown:
      return "proposed_known";
    case ControllerKind::kSongHuang:
      return "song_huang";
    case ControllerKind::kPd:
      return "pd";
    case ControllerKind::kComputedTorque:
      return "computed_torque";
    case ControllerKind::kOpenLoop:
      return "open_loop";
  }
  return "unknown";
}

absl::StatusOr<ControllerKind> ParseControllerKind(std::string_view name) {
  for (ControllerKind k : kAllControllers) {
    if (name == ControllerName(k)) return k;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "unknown controller \"", internal::ToAbsl(name),
      "\"; known: ", absl::StrJoin(kAllControllers, ", ", [](std::string* out, ControllerKind k) {
        absl::StrAppend(out, internal::ToAbsl(ControllerName(k)));
      })));
}

}  // namespace armbench::controllers
