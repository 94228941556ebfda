#include "server/remote_controller.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "base/field_path.h"
#include "sim/metrics.h"
#include "sim/signals.h"

namespace armbench::server {

RemoteController::RemoteController(int m, std::vector<DeclaredState> states, Exchange exchange)
    : m_(m), declared_(std::move(states)), exchange_(std::move(exchange)) {
  for (const DeclaredState& s : declared_) {
    infos_.push_back({.name = s.name, .width = s.width, .unit = s.unit, .kind = s.kind,
                      .doc = s.doc});
  }
  states_width_ = controllers::StatesWidth(infos_, m_);
  held_u_.setZero(m_);
  held_states_.assign(static_cast<std::size_t>(states_width_), 0.0);
}

absl::Status RemoteController::CheckDeclarations(std::span<const DeclaredState> states) {
  const base::FieldPath root = base::FieldPath().Field("states");
  if (states.size() > static_cast<std::size_t>(kMaxStates)) {
    return base::Check::Invalid(root, absl::StrCat("at most ", kMaxStates, " states, got ",
                                                   states.size()));
  }
  const auto taken = [](std::string_view name) {
    return sim::FindLoopSignal(name) != nullptr;
  };
  const auto metric_taken = [](std::string_view name) {
    for (const auto& metric : sim::kMetricTable) {
      for (const auto& state_metric : sim::kStateMetricTable) {
        if (metric.name == std::string(state_metric.prefix).append(name)) return true;
      }
    }
    return false;
  };
  for (std::size_t i = 0; i < states.size(); ++i) {
    const base::FieldPath name_path = root.Index(i).Field("name");
    const std::string& name = states[i].name;
    const bool snake = !name.empty() && name.size() <= 32 && name.front() >= 'a' &&
                       name.front() <= 'z' &&
                       name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") ==
                           std::string::npos;
    if (!snake) {
      return base::Check::Invalid(
          name_path, absl::StrCat("must be lower snake case ([a-z][a-z0-9_]*, at most 32 "
                                  "characters), got '", name, "'"));
    }
    if (taken(name)) {
      return base::Check::Invalid(name_path, absl::StrCat("'", name, "' is a signal of the loop"));
    }
    if (states[i].kind == controllers::StateKind::kAdaptive && metric_taken(name)) {
      return base::Check::Invalid(name_path, absl::StrCat("'", name, "': its metrics max_", name,
                                                          " or final_", name, " are the loop's"));
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (states[j].name == name) {
        return base::Check::Invalid(
            name_path, absl::StrCat("'", name, "' is declared twice (states[", j, "] too)"));
      }
    }
  }
  return absl::OkStatus();
}

void RemoteController::reset() {
  tick_ = 0;
  held_ticks_left_ = 0;
  answer_arrived_ = false;
  status_ = absl::OkStatus();
}

absl::Status RemoteController::CheckAction(std::span<const double> u, int m) {
  if (static_cast<int>(u.size()) != m) {
    return absl::InvalidArgumentError(
        absl::StrCat("u: must have ", m, " values (one per joint), got ", u.size()));
  }
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (absl::Status s = base::Check::Finite(base::FieldPath().Field("u").Index(i), u[i]);
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

void RemoteController::compute(const controllers::ControlInput& in, double /*h*/,
                               Eigen::Ref<Eigen::VectorXd> u, std::span<double> states) {
  if (!status_.ok()) return;  // the run is ending: hold u
  if (held_ticks_left_ > 0) {  // answered already (the batched lockstep)
    --held_ticks_left_;
    ++tick_;
    u = held_u_;
    std::copy(held_states_.begin(), held_states_.end(), states.begin());
    return;
  }
  answer_arrived_ = false;
  absl::StatusOr<Answer> answer = exchange_(tick_, in);
  if (!answer.ok()) {
    status_ = answer.status();
    return;
  }
  absl::Status checked = CheckAction(answer->u, m_);
  if (checked.ok() && static_cast<int>(answer->states.size()) != states_width_) {
    checked = absl::InvalidArgumentError(absl::StrCat(
        "states: must have ", states_width_, " values (the declared states', per-joint ones m = ",
        m_, " each), got ", answer->states.size()));
  }
  if (!checked.ok()) {
    status_ = absl::Status(checked.code(), absl::StrCat(checked.message(), " (tick ", tick_,
                                                        ", t = ", in.t, " s)"));
    return;
  }
  ++tick_;
  u = Eigen::Map<const Eigen::VectorXd>(answer->u.data(), m_);
  std::copy(answer->states.begin(), answer->states.end(), states.begin());
  if (answer->hold_ticks > 0) {
    held_ticks_left_ = answer->hold_ticks;
    held_u_ = u;
    std::copy(answer->states.begin(), answer->states.end(), held_states_.begin());
  }
}

}  // namespace armbench::server
