#include "scenes/fault_kinds.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace armbench::scenes {
namespace fault_kinds_internal {

using base::Check;
using base::FieldPath;

constexpr FaultParam kDelayParams[] = {
    {"tau", FaultBound::kPositive, false, "s",
     "transport delay τ: u_a(t) is built from u(t − τ) (u = 0 before t = 0); a multiple of dt, "
     "<= the run's duration"},
};
constexpr FaultParam kDeadZoneParams[] = {
    {"width", FaultBound::kNonNegative, false, "(u)",
     "half-width w: |v| <= w gives 0, else v − w·sign(v)"},
};
constexpr FaultParam kLagParams[] = {
    {"time_constant", FaultBound::kPositive, false, "s",
     "T of the first-order lag T·ẏ = v − y (exact per physics step: y += (1 − e^(−dt/T))(v − y))"},
};
constexpr FaultParam kRateLimitParams[] = {
    {"rate", FaultBound::kPositive, false, "(u)/s", "r: |u_a(t + dt) − u_a(t)| <= r·dt"},
};
constexpr FaultParam kLockParams[] = {
    {"value", FaultBound::kFinite, true, "(u)",
     "the held output, within the saturation limit; unset: the actuator's output at onset"},
};
constexpr FaultParam kHardOverParams[] = {
    {"direction", FaultBound::kSign, false, "",
     "+1 drives u_a,i to +limit_i, −1 to −limit_i (needs faults.saturation_limits)"},
};
constexpr FaultParam kBiasParams[] = {
    {"bias", FaultBound::kFinite, false, "(q)", "β added to the measurement"},
};
constexpr FaultParam kDriftParams[] = {
    {"rate", FaultBound::kFinite, false, "(q)/s",
     "the measurement gains rate·(t − t_start) over the window"},
};
constexpr FaultParam kNoiseParams[] = {
    {"std", FaultBound::kNonNegative, false, "(q)",
     "σ of the zero-mean Gaussian noise added at each control tick (SplitMix64, Box–Muller)"},
    {"seed", FaultBound::kSeed, false, "", "the generator's seed: the same seed draws the same"},
};
constexpr FaultParam kQuantizationParams[] = {
    {"counts_per_revolution", FaultBound::kPositive, false, "",
     "encoder counts per 2π: q is rounded to 2π/counts, q̇ to (2π/counts)/control period"},
};
constexpr FaultParam kDropoutParams[] = {
    {"probability", FaultBound::kProbability, false, "",
     "chance per control tick that the reading is lost (the last value is held)"},
    {"seed", FaultBound::kSeed, false, "", "the generator's seed: the same seed draws the same"},
};

double Limit(const FaultCheckContext& context, int joint) {
  const std::vector<double>& limits = context.faults->saturation_limits;
  if (limits.empty()) return kForever;
  return limits.size() == 1 ? limits[0] : limits[static_cast<std::size_t>(joint - 1)];
}

absl::Status CheckDelay(const StageFault& f, const FaultCheckContext& c, const FieldPath& path) {
  const double tau = f.params[0];
  const FieldPath field = path.Field("delay").Field("tau");
  if (tau > c.duration) {
    return Check::Violated(field,
                           absl::StrCat("<= the run's duration ", base::Shortest(c.duration)), tau);
  }
  const double steps = tau / c.dt;
  if (steps > kMaxDelaySteps) {
    return Check::Violated(field,
                           absl::StrCat("<= ", base::Shortest(kMaxDelaySteps), "·dt = ",
                                        base::Shortest(kMaxDelaySteps * c.dt), " (its buffer)"),
                           tau);
  }
  if (std::abs(steps - std::round(steps)) > 1e-9 * steps) {
    return Check::Violated(field, absl::StrCat("a multiple of dt = ", base::Shortest(c.dt)), tau);
  }
  return absl::OkStatus();
}

absl::Status CheckLock(const StageFault& f, const FaultCheckContext& c, const FieldPath& path) {
  const double value = f.params[0];
  const double limit = Limit(c, f.joint);
  if (!std::isnan(value) && std::abs(value) > limit) {
    return Check::Violated(path.Field("lock").Field("value"),
                           absl::StrCat("within the saturation limit ±", base::Shortest(limit)),
                           value);
  }
  return absl::OkStatus();
}

absl::Status CheckHardOver(const StageFault& f, const FaultCheckContext& c,
                           const FieldPath& path) {
  (void)f;
  if (c.faults->saturation_limits.empty()) {
    return Check::Invalid(path.Field("hard_over"),
                          "drives the actuator to its limit: needs faults.saturation_limits");
  }
  return absl::OkStatus();
}

constexpr std::string_view kStuck =
    "breaks the paper's actuator model (af): u_a no longer follows b·ρ·u, so no 0 < ρ <= 1 "
    "describes it (Assumption 4 fails for this actuator)";

constexpr FaultKindRow kRows[] = {
    {"delay", FaultPlace::kActuator,
     "transport delay: the paper's stage gets u(t − τ) instead of u(t)", kDelayParams,
     "u_a (u stays the law's command)",
     "breaks the paper's delay-free loop (no delay in (af) or the stability proof)", true,
     CheckDelay},
    {"dead_zone", FaultPlace::kActuator, "dead zone: small outputs are lost", kDeadZoneParams,
     "u_a", "keeps (af)'s form only outside the zone; inside, ρ = 0 (Assumption 4 fails there)",
     false, nullptr},
    {"lag", FaultPlace::kActuator, "first-order actuator lag T·u̇_a = v − u_a", kLagParams, "u_a",
     "breaks the paper's static actuator (af): u_a has its own dynamics", true, nullptr},
    {"rate_limit", FaultPlace::kActuator, "rate limit |u̇_a| <= r", kRateLimitParams, "u_a",
     "keeps (af) while the command is slow; a fast command is not followed", false, nullptr},
    {"lock", FaultPlace::kActuator, "lock-in-place: u_a,i held constant (stuck actuator)",
     kLockParams, "u_a", kStuck, true, CheckLock},
    {"float", FaultPlace::kActuator, "float: the actuator gives no output, u_a,i = 0", {}, "u_a",
     "ρ_i = 0: outside the paper's 0 < ρ <= 1 (Assumption 4 fails)", true, nullptr},
    {"hard_over", FaultPlace::kActuator,
     "hard-over: u_a,i driven to ±limit_i whatever the command", kHardOverParams, "u_a", kStuck,
     true, CheckHardOver},
    {"bias", FaultPlace::kSensor, "sensor bias: y = x + β", kBiasParams, "q_meas, dq_meas",
     "outside the paper (it assumes q and q̇ measured exactly)", true, nullptr},
    {"drift", FaultPlace::kSensor, "sensor drift: y = x + rate·(t − t_start)", kDriftParams,
     "q_meas, dq_meas", "outside the paper (it assumes q and q̇ measured exactly)", true, nullptr},
    {"noise", FaultPlace::kSensor, "Gaussian sensor noise: y = x + σ·N(0, 1)", kNoiseParams,
     "q_meas, dq_meas", "outside the paper (it assumes q and q̇ measured exactly)", true, nullptr},
    {"quantization", FaultPlace::kSensor, "encoder quantization: y rounded to its quantum",
     kQuantizationParams, "q_meas, dq_meas",
     "outside the paper (it assumes q and q̇ measured exactly)", true, nullptr},
    {"frozen", FaultPlace::kSensor, "frozen sensor: y holds its last value before onset", {},
     "q_meas, dq_meas", "outside the paper (it assumes q and q̇ measured exactly)", true,
     nullptr},
    {"dropout", FaultPlace::kSensor,
     "dropout: each control tick the reading is lost with a probability (last value held)",
     kDropoutParams, "q_meas, dq_meas",
     "outside the paper (it assumes q and q̇ measured exactly)", true, nullptr},
};

absl::Status CheckParam(const FaultParam& p, double v, const FieldPath& field) {
  if (std::isnan(v) && p.optional) return absl::OkStatus();
  switch (p.bound) {
    case FaultBound::kFinite: return Check::Finite(field, v);
    case FaultBound::kPositive: return Check::Positive(field, v);
    case FaultBound::kNonNegative: return Check::NonNegative(field, v);
    case FaultBound::kProbability:
      return v >= 0.0 && v <= 1.0 ? absl::OkStatus()
                                  : Check::Violated(field, FaultBoundText(p.bound), v);
    case FaultBound::kSign:
      return v == 1.0 || v == -1.0 ? absl::OkStatus()
                                   : Check::Violated(field, FaultBoundText(p.bound), v);
    case FaultBound::kSeed:
      return v >= 0.0 && v <= 0x1p53 && v == std::floor(v)
                 ? absl::OkStatus()
                 : Check::Violated(field, FaultBoundText(p.bound), v);
  }
  return absl::OkStatus();
}

}  // namespace fault_kinds_internal

std::string_view FaultBoundText(FaultBound bound) {
  switch (bound) {
    case FaultBound::kFinite: return "finite";
    case FaultBound::kPositive: return "> 0";
    case FaultBound::kNonNegative: return ">= 0";
    case FaultBound::kProbability: return "in [0, 1]";
    case FaultBound::kSign: return "+1 or -1";
    case FaultBound::kSeed: return "an integer in [0, 2^53]";
  }
  return "finite";
}

std::span<const FaultKindRow> FaultKinds() { return fault_kinds_internal::kRows; }

const FaultKindRow* FindFaultKind(std::string_view name, FaultPlace place) {
  for (const FaultKindRow& row : FaultKinds()) {
    if (row.name == name && row.place == place) return &row;
  }
  return nullptr;
}

absl::Status CheckStageFault(const StageFault& fault, FaultPlace place,
                             const FaultCheckContext& context, const base::FieldPath& path) {
  using base::Check;
  const FaultKindRow* row = FindFaultKind(fault.kind, place);
  if (row == nullptr) {
    std::string known;
    for (const FaultKindRow& r : FaultKinds()) {
      if (r.place == place) {
        absl::StrAppend(&known, known.empty() ? "" : ", ", base::ToAbsl(r.name));
      }
    }
    return Check::Invalid(path, absl::StrCat("unknown fault kind '", fault.kind, "' (known: ",
                                             known, ")"));
  }
  if (fault.joint < 1 || fault.joint > context.m) {
    return Check::Violated(path.Field("joint"), absl::StrCat("in [1, ", context.m, "]"),
                           fault.joint);
  }
  if (absl::Status s = Check::NonNegative(path.Field("t_start"), fault.t_start); !s.ok()) {
    return s;
  }
  if (absl::Status s = Check::Greater(path.Field("t_end"), fault.t_end, "t_start", fault.t_start);
      !s.ok()) {
    return s;
  }
  if (fault.params.size() != row->params.size()) {
    return Check::Count(path.Field(row->name), fault.params.size(), row->params.size(),
                        "parameters");
  }
  for (std::size_t i = 0; i < row->params.size(); ++i) {
    const FaultParam& p = row->params[i];
    if (absl::Status s = fault_kinds_internal::CheckParam(
            p, fault.params[i], path.Field(row->name).Field(std::string(p.name)));
        !s.ok()) {
      return s;
    }
  }
  return row->check != nullptr ? row->check(fault, context, path) : absl::OkStatus();
}

std::vector<std::string> StageFaultWarnings(const FaultScenarioSpec& faults,
                                            const base::FieldPath& path) {
  std::vector<std::string> warnings;
  for (const auto& [list, place, name] :
       {std::tuple{&faults.actuator_faults, FaultPlace::kActuator, "actuator_faults"},
        std::tuple{&faults.sensor_faults, FaultPlace::kSensor, "sensor_faults"}}) {
    for (std::size_t i = 0; i < list->size(); ++i) {
      const FaultKindRow* row = FindFaultKind((*list)[i].kind, place);
      if (row == nullptr || !row->leaves_paper) continue;
      warnings.push_back(
          absl::StrCat(path.Field(name).Index(i).Field(std::string(row->name)).str(),
                       ": leaves the paper's assumptions: ", base::ToAbsl(row->assumptions)));
    }
  }
  return warnings;
}

std::string FaultKindsMarkdown() {
  std::string out =
      "# Faults\n\n"
      "<!-- Generated from FaultKinds() (scenes/fault_kinds.h) by scenes::FaultKindsMarkdown();\n"
      "     tests/scenes/fault_kinds_test.cc fails when this file differs. Regenerate:\n"
      "     ARMBENCH_UPDATE_DOCS=1 build/tests/scenes/armbench_scenes_test "
      "--gtest_filter='FaultKinds.*' -->\n\n"
      "The paper's fault model (af) is `faults.actuators` (ρ_i(t), ε_i(t) per segment), "
      "`faults.polarity` (b) and `faults.saturation_limits` (docs/scenarios.md). Around it the "
      "loop runs an actuator chain and a sensor chain of the kinds below, each fault on one "
      "actuator or one joint's q or q̇ over a window [t_start, t_end) (`joint` is 1-based; "
      "`t_start` defaults to 0, `t_end` to forever). A run without them runs the paper's loop "
      "bit for bit and pays nothing for the chains.\n\n"
      "## The loop\n\n"
      "    t → reference q_d(t)\n"
      "      → sensor chain (at each control tick): true q, q̇ → bias → drift → noise → "
      "quantization → frozen → dropout → q_meas, dq_meas\n"
      "      → law (reads q_meas, dq_meas; u held over the control period)\n"
      "      → actuator chain (every physics step): u → delay → sat(b·ρ(t)·ũ + ε(t)) → dead zone "
      "→ lag → rate limit → lock / float / hard-over → u_a\n"
      "      → plant (true q, q̇)\n\n"
      "Stages of one kind apply in the order given. The stages after the saturation never "
      "leave its limits: the dead zone shrinks a value, the lag and the rate limit move between "
      "values inside them, a lock value is checked against them and hard-over is the limit. "
      "The overrides come last: a stuck actuator is stuck whatever the stages before it do; of "
      "two overrides active at once the later in the list above wins.\n\n"
      "**Delay.** τ must be a multiple of dt (the buffer holds τ/dt physics steps, at most "
      "2^20, allocated before the run). The delayed command is the law's u as held at step "
      "k − τ/dt: when τ is not a multiple of the control period the delayed u_a still changes "
      "once per control period, but between the control ticks, τ after each.\n\n"
      "**Sensors** are read at the control ticks; q_meas and dq_meas hold between them, like u. "
      "Noise and dropout draw from their own SplitMix64 (base/split_mix64.h) seeded by `seed`, "
      "one draw per tick in the window: the same seed gives the same draws on every machine. "
      "Quantization rounds q to 2π/counts and q̇ to (2π/counts)/control period.\n\n"
      "**Which state.** The law (and an open-loop law's expressions) reads the measured state; "
      "the metrics, e = q − q_d, the divergence watch, the ρ(t) expressions and Assumption 4 use "
      "the true one (docs/metrics.md).\n\n"
      "**The paper's assumptions.** A run with a fault marked *leaves* below still runs; its "
      "RunHeader says so in its warnings, one line per fault.\n\n"
      "## Kinds\n\n"
      "Units: (u) is the plant's input unit (N·m on an arm), (q) the sensed signal's (rad for "
      "q, rad/s for q̇). `armbench list faults` prints the same table.\n";
  for (const FaultPlace place : {FaultPlace::kActuator, FaultPlace::kSensor}) {
    absl::StrAppend(&out, place == FaultPlace::kActuator
                              ? "\n### Actuator faults (`faults.actuator_faults[]`)\n"
                              : "\n### Sensor faults (`faults.sensor_faults[]`, with `signal`: "
                                "SENSED_SIGNAL_Q or SENSED_SIGNAL_DQ)\n");
    for (const FaultKindRow& row : FaultKinds()) {
      if (row.place != place) continue;
      absl::StrAppend(&out, "\n#### `", base::ToAbsl(row.name), "`",
                      row.leaves_paper ? " (leaves)" : "", "\n\n", base::ToAbsl(row.doc),
                      ". Shows in ", base::ToAbsl(row.records), "; ", base::ToAbsl(row.assumptions),
                      ".\n");
      if (row.params.empty()) continue;
      out += "\n| parameter | bound | unit | doc |\n|---|---|---|---|\n";
      for (const FaultParam& p : row.params) {
        absl::StrAppend(&out, "| `", base::ToAbsl(p.name), "` | ",
                        base::ToAbsl(FaultBoundText(p.bound)), p.optional ? ", optional" : "",
                        " | ", p.unit.empty() ? "-" : base::ToAbsl(p.unit), " | ",
                        base::ToAbsl(p.doc), " |\n");
      }
    }
  }
  return out;
}

double FirstStageFaultTime(const FaultScenarioSpec& faults) {
  double first = kForever;
  for (const auto* list : {&faults.actuator_faults, &faults.sensor_faults}) {
    for (const StageFault& f : *list) {
      if (f.t_start > 0.0) first = std::min(first, f.t_start);
      if (f.t_end > 0.0 && std::isfinite(f.t_end)) first = std::min(first, f.t_end);
    }
  }
  return first;
}

}  // namespace armbench::scenes
