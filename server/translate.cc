#include "server/translate.h"

#include <cmath>
#include <memory>
#include <utility>

#include "absl/strings/str_cat.h"
#include "scenes/presets.h"
#include "server/bindings.h"

namespace armbench::server {
namespace {

namespace pb = google::protobuf;
using controllers::ControllerKind;
using internal::Bindings;

// ---- Controller parameters -------------------------------------------------------------------

Bindings<controllers::NussbaumParams> NussbaumBindings() {
  using S = controllers::NussbaumParams;
  return {
      internal::Choice<S>(ARMBENCH_BIND(kind), v1::NussbaumKind_descriptor(),
                          controllers::NussbaumName, controllers::ParseNussbaumKind,
                          "Nussbaum function ħ(ζ)"),
      internal::Number<S>(ARMBENCH_BIND(a), "> 0", "", "growth rate a of exp(a·ζ²) (exp_sq_cos)"),
      internal::Number<S>(ARMBENCH_BIND(b), "> 0", "", "frequency b of cos(b·π·ζ) (exp_sq_cos)"),
  };
}

Bindings<controllers::NuParams> NuBindings() {
  using S = controllers::NuParams;
  return {
      internal::Choice<S>(ARMBENCH_BIND(kind), v1::NuKind_descriptor(), controllers::NuName,
                          controllers::ParseNuKind, "form of ν(t) in θ̂φ²s/(φ‖s‖+ν(t))"),
      internal::Number<S>(ARMBENCH_BIND(nu0), "> 0", "", "ν(0)"),
      internal::Number<S>(ARMBENCH_BIND(c), "> 0", "1/s", "decay rate c of ν0·exp(−c·t) (exp)"),
  };
}

Bindings<controllers::CoreFunctionParams> CoreBindings() {
  using S = controllers::CoreFunctionParams;
  return {
      internal::Choice<S>(ARMBENCH_BIND(kind), v1::CoreFunctionKind_descriptor(),
                          controllers::CoreFunctionName, controllers::ParseCoreFunctionKind,
                          "core function φ: robot (Section V) or mimo (Section IV)"),
      internal::Flag<S>(ARMBENCH_BIND(include_s_term),
                        "include the ½‖·‖‖s‖ term of φ (Remark 7)"),
  };
}

// The fields the proposed and the known-direction laws share (same names in both structs).
template <class S>
Bindings<S> AdaptiveBindings() {
  Bindings<S> out = {
      internal::Number<S>(ARMBENCH_BIND(k), "> 0", "", "robust gain k"),
      internal::Number<S>(ARMBENCH_BIND(lambda1), "> 0", "1/s", "filtered-error slope λ1"),
      internal::Number<S>(ARMBENCH_BIND(sigma2), "> 0", "", "θ̂ adaptation rate σ2"),
      internal::Number<S>(ARMBENCH_BIND(theta_hat0), ">= 0", "", "initial estimate θ̂(0)"),
  };
  Append(out, internal::Nested<S>(ARMBENCH_BIND(nu), NuBindings()));
  return Append(out, internal::Nested<S>(ARMBENCH_BIND(core), CoreBindings()));
}

Bindings<controllers::ProposedParams> ProposedBindings() {
  using S = controllers::ProposedParams;
  Bindings<S> out = {
      internal::Number<S>(ARMBENCH_BIND(sigma1), "> 0", "", "Nussbaum adaptation rate σ1"),
      internal::Number<S>(ARMBENCH_BIND(zeta0), ">= 0", "", "initial Nussbaum argument ζ(0)"),
  };
  Append(out, internal::Nested<S>(ARMBENCH_BIND(nussbaum), NussbaumBindings()));
  return Append(out, AdaptiveBindings<S>());
}

// PD and computed torque: the same two gains, in different units.
template <class S>
Bindings<S> GainBindings(std::string kp_unit, std::string kd_unit) {
  return {
      internal::Number<S>(ARMBENCH_BIND(kp), "> 0", std::move(kp_unit), "proportional gain kp"),
      internal::Number<S>(ARMBENCH_BIND(kd), ">= 0", std::move(kd_unit), "derivative gain kd"),
  };
}

Bindings<controllers::OpenLoopParams> OpenLoopBindings() {
  using S = controllers::OpenLoopParams;
  return {internal::Expressions<S>(ARMBENCH_BIND_AS("torques", torque),
                                   "u_i(t) per joint [N·m]; empty: zero torque")};
}

struct ControllerDoc {
  ControllerKind kind;
  std::string_view description;
};
constexpr ControllerDoc kControllerDocs[] = {
    {ControllerKind::kProposed,
     "unknown-direction law (fu2)/(fa2): u = ħ(ζ)·(k·s + θ̂φ²s/(φ‖s‖+ν(t))), ζ̇ = σ1·sᵀη"},
    {ControllerKind::kProposedKnown, "known-direction law (ru2): u = −k·s − θ̂φ²s/(φ‖s‖+ν(t))"},
    {ControllerKind::kSongHuang,
     "Song–Huang 2016 baseline: (ru2) with a constant ν and φ without the ½‖q̇‖‖s‖ term"},
    {ControllerKind::kPd, "u = −kp·e − kd·ė"},
    {ControllerKind::kComputedTorque,
     "u = M(q)(q̈_d − kp·e − kd·ė) + C(q,q̇)q̇ + G(q) from the nominal arm (arm scenes only)"},
    {ControllerKind::kOpenLoop, "u_i(t) given as one expression per joint (default: zero)"},
};

// Calls fn(params, bindings) with the set's parameters of `kind` and their bindings. Set is
// ControllerSet or const ControllerSet.
template <class Set, class Fn>
decltype(auto) VisitParams(ControllerKind kind, Set& set, Fn&& fn) {
  static const auto proposed = ProposedBindings();
  static const auto known = AdaptiveBindings<controllers::ProposedKnownParams>();
  static const auto pd = GainBindings<controllers::PdParams>("N·m/rad", "N·m·s/rad");
  static const auto ct = GainBindings<controllers::ComputedTorqueParams>("1/s²", "1/s");
  static const auto open_loop = OpenLoopBindings();
  switch (kind) {
    case ControllerKind::kProposed: return fn(set.proposed, proposed);
    case ControllerKind::kProposedKnown: return fn(set.proposed_known, known);
    case ControllerKind::kSongHuang: return fn(set.song_huang, known);
    case ControllerKind::kPd: return fn(set.pd, pd);
    case ControllerKind::kComputedTorque: return fn(set.computed_torque, ct);
    case ControllerKind::kOpenLoop: break;
  }
  return fn(set.open_loop, open_loop);
}

// ---- Scene, faults, reference, options --------------------------------------------------------

Bindings<scenes::LinkSpec> LinkBindings() {
  using S = scenes::LinkSpec;
  return {
      internal::Number<S>(ARMBENCH_BIND(mass), "> 0", "kg", "link mass"),
      internal::Number<S>(ARMBENCH_BIND(length), ">= 0", "m", "link length"),
      internal::Number<S>(ARMBENCH_BIND(com_offset), "finite", "m", "COM offset along the link"),
      internal::Fixed<S>(ARMBENCH_BIND(inertia_diag), "kg·m²", "principal inertia about the COM"),
      internal::Fixed<S>(ARMBENCH_BIND(joint_axis), "", "unit joint axis in the link frame"),
  };
}

Bindings<scenes::ArmSpec> ArmBindings() {
  using S = scenes::ArmSpec;
  return {
      internal::Messages<S>(ARMBENCH_BIND(links),
                            std::make_shared<const Bindings<scenes::LinkSpec>>(LinkBindings()),
                            "links from the base outwards"),
      internal::Fixed<S>(ARMBENCH_BIND(base_position), "m", "base position"),
      internal::Fixed<S>(ARMBENCH_BIND(base_orientation), "", "base orientation (x, y, z, w)"),
      internal::Fixed<S>(ARMBENCH_BIND(gravity), "m/s²", "gravity"),
  };
}

Bindings<scenes::SceneSpec> SceneBindings() {
  using S = scenes::SceneSpec;
  return {
      internal::Doubles<S>(ARMBENCH_BIND(q0), "rad", "initial joint positions"),
      internal::Doubles<S>(ARMBENCH_BIND(dq0), "rad/s", "initial joint velocities"),
  };
}

Bindings<scenes::FaultSegment> SegmentBindings() {
  using S = scenes::FaultSegment;
  return {
      internal::Number<S>(ARMBENCH_BIND(t_start), "finite", "s", "segment start"),
      internal::Number<S>(ARMBENCH_BIND(t_end), "> t_start", "s", "segment end; unset: forever"),
      internal::Text<S>(ARMBENCH_BIND(rho), "effectiveness ρ_i(t)"),
      internal::Text<S>(ARMBENCH_BIND(epsilon), "additive fault ε_i(t) [N·m]"),
  };
}

using ActuatorProfile = std::vector<scenes::FaultSegment>;

Bindings<ActuatorProfile> ActuatorBindings() {
  return {internal::Messages<ActuatorProfile>(
      "segments", [](auto& segments) -> auto& { return segments; },
      std::make_shared<const Bindings<scenes::FaultSegment>>(SegmentBindings()),
      "segments [t_start, t_end)")};
}

std::string_view PolarityName(double b) { return b < 0 ? "negative" : "positive"; }
absl::StatusOr<double> ParsePolarity(std::string_view name) {
  if (name == "positive") return 1.0;
  if (name == "negative") return -1.0;
  return absl::InvalidArgumentError(absl::StrCat("unknown polarity ", std::string(name)));
}

Bindings<scenes::FaultScenarioSpec> FaultBindings() {
  using S = scenes::FaultScenarioSpec;
  return {
      internal::Choice<S>(ARMBENCH_BIND(polarity), v1::Polarity_descriptor(), PolarityName,
                          ParsePolarity, "actuator polarity b"),
      internal::Messages<S>(ARMBENCH_BIND(actuators),
                            std::make_shared<const Bindings<ActuatorProfile>>(ActuatorBindings()),
                            "per-actuator fault profiles"),
      internal::Expressions<S>(ARMBENCH_BIND_AS("disturbances", disturbance),
                               "τ_d per joint [N·m]"),
      internal::Doubles<S>(ARMBENCH_BIND_AS("saturation_limits", saturation), "N·m",
                           "|u_a,i| limits"),
  };
}

Bindings<scenes::Sinusoid> SinusoidBindings() {
  using S = scenes::Sinusoid;
  return {
      internal::Number<S>(ARMBENCH_BIND(offset), "finite", "rad", "offset"),
      internal::Number<S>(ARMBENCH_BIND(amplitude), "finite", "rad", "amplitude"),
      internal::Number<S>(ARMBENCH_BIND(omega), "finite", "rad/s", "angular frequency"),
      internal::Number<S>(ARMBENCH_BIND(phase), "finite", "rad", "phase"),
  };
}

Bindings<scenes::ReferenceSpec> ReferenceBindings() {
  using S = scenes::ReferenceSpec;
  return {
      internal::Messages<S>(ARMBENCH_BIND(sinusoids),
                            std::make_shared<const Bindings<scenes::Sinusoid>>(SinusoidBindings()),
                            "one sinusoid per joint"),
      internal::Expressions<S>(ARMBENCH_BIND_AS("positions", position), "q_d,i(t) [rad]"),
      internal::Expressions<S>(ARMBENCH_BIND_AS("velocities", velocity), "q̇_d,i(t) [rad/s]"),
      internal::Expressions<S>(ARMBENCH_BIND_AS("accelerations", acceleration),
                               "q̈_d,i(t) [rad/s²]"),
  };
}

Bindings<scenes::RunOptions> OptionBindings() {
  using S = scenes::RunOptions;
  return {
      internal::Number<S>(ARMBENCH_BIND(dt), "> 0", "s", "physics step"),
      internal::Number<S>(ARMBENCH_BIND(control_period), "multiple of dt", "s", "control period"),
      internal::Number<S>(ARMBENCH_BIND(duration), "> 0", "s", "simulated duration"),
      internal::Integer<S>(ARMBENCH_BIND(decimation), ">= 1", "record every n-th step"),
      internal::Number<S>(ARMBENCH_BIND(max_joint_velocity), "> 0", "rad/s", "divergence bound"),
      internal::Number<S>(ARMBENCH_BIND(settle_band), "> 0", "rad", "settling band on ‖e‖"),
  };
}

// Every table once (building them allocates; the tables are immutable).
struct Tables {
  Bindings<scenes::ArmSpec> arm = ArmBindings();
  Bindings<scenes::SceneSpec> scene = SceneBindings();
  Bindings<scenes::FaultScenarioSpec> faults = FaultBindings();
  Bindings<scenes::ReferenceSpec> reference = ReferenceBindings();
  Bindings<scenes::RunOptions> options = OptionBindings();
};
const Tables& T() {
  static const Tables tables;
  return tables;
}

absl::Status ClearFlagConflict(bool clear, const char* flag, int given, const char* list) {
  if (clear && given > 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("faults.", flag, ": must be false when faults.", list, " is given"));
  }
  return absl::OkStatus();
}

absl::Status ApplyFaults(const v1::FaultScenario& faults, scenes::FaultScenarioSpec* spec) {
  for (const auto& [clear, flag, given, list] :
       {std::tuple{faults.clear_actuators(), "clear_actuators", faults.actuators_size(),
                   "actuators"},
        std::tuple{faults.clear_disturbances(), "clear_disturbances", faults.disturbances_size(),
                   "disturbances"},
        std::tuple{faults.clear_saturation_limits(), "clear_saturation_limits",
                   faults.saturation_limits_size(), "saturation_limits"}}) {
    if (absl::Status s = ClearFlagConflict(clear, flag, given, list); !s.ok()) return s;
  }
  if (faults.clear_actuators()) spec->actuators.clear();
  if (faults.clear_disturbances()) spec->disturbance.clear();
  if (faults.clear_saturation_limits()) spec->saturation.clear();
  return internal::Apply(T().faults, faults, "faults.", *spec);
}

absl::Status ApplyReference(const v1::Reference& reference, scenes::ReferenceSpec* spec) {
  const bool sinusoids = reference.sinusoids_size() > 0;
  const bool expressions = reference.positions_size() + reference.velocities_size() +
                               reference.accelerations_size() > 0;
  if (sinusoids && expressions) {
    return absl::InvalidArgumentError(
        "reference: give either sinusoids or positions/velocities/accelerations, not both");
  }
  if (sinusoids || expressions) *spec = scenes::ReferenceSpec{};
  if (expressions) spec->kind = scenes::ReferenceSpec::Kind::kExpression;
  return internal::Apply(T().reference, reference, "reference.", *spec);
}

}  // namespace

absl::StatusOr<ResolvedRun> ResolveScenario(std::string_view preset, const v1::Scene& scene,
                                            const v1::FaultScenario& faults,
                                            const v1::Reference& reference,
                                            const v1::RunOptions& options) {
  ResolvedRun run;
  if (!preset.empty()) {
    auto found = scenes::FindPreset(preset);
    if (!found.ok()) return found.status();
    run.scenario = *std::move(found);
  }
  scenes::Scenario& s = run.scenario;
  if (scene.has_arm()) s.scene.kind = scenes::SceneKind::kArm;
  if (scene.has_paper_mimo2()) s.scene.kind = scenes::SceneKind::kPaperMimo2;
  if (absl::Status st = internal::Apply(T().scene, scene, "scene.", s.scene); !st.ok()) return st;
  if (absl::Status st = internal::Apply(T().arm, scene.arm(), "scene.arm.", s.scene.arm);
      !st.ok()) {
    return st;
  }
  if (absl::Status st = ApplyFaults(faults, &s.faults); !st.ok()) return st;
  if (absl::Status st = ApplyReference(reference, &s.reference); !st.ok()) return st;
  if (absl::Status st = internal::Apply(T().options, options, "options.", s.options); !st.ok()) {
    return st;
  }
  if (options.has_chunk_samples()) {
    if (options.chunk_samples() < 1) {
      return absl::InvalidArgumentError(absl::StrCat("options.chunk_samples: must be >= 1, got ",
                                                     options.chunk_samples()));
    }
    run.chunk_samples = options.chunk_samples();
  }
  return run;
}

bool HasController(const v1::Controller& controller) {
  return controller.params_case() != v1::Controller::PARAMS_NOT_SET;
}

absl::Status ApplyController(const v1::Controller& controller, absl::string_view prefix,
                             scenes::Scenario* scenario) {
  const pb::Reflection* r = controller.GetReflection();
  const pb::FieldDescriptor* field = r->GetOneofFieldDescriptor(
      controller, v1::Controller::descriptor()->FindOneofByName("params"));
  if (field == nullptr) return absl::OkStatus();
  auto kind = controllers::ParseControllerKind(field->name());
  if (!kind.ok()) return kind.status();
  scenario->controller = *kind;
  const std::string path = absl::StrCat(prefix, "controller.", field->name(), ".");
  return VisitParams(*kind, scenario->controllers, [&](auto& params, const auto& bindings) {
    return internal::Apply(bindings, r->GetMessage(controller, field), path, params);
  });
}

v1::Controller ControllerToProto(const controllers::ControllerSet& set, ControllerKind kind) {
  v1::Controller out;
  pb::Message* params = out.GetReflection()->MutableMessage(
      &out, v1::Controller::descriptor()->FindFieldByName(
                std::string(controllers::ControllerName(kind))));
  VisitParams(kind, set, [&](const auto& p, const auto& bindings) {
    internal::Export(bindings, p, params);
  });
  return out;
}

v1::Scenario ScenarioToProto(const scenes::Scenario& s, int chunk_samples) {
  v1::Scenario out;
  out.set_preset(s.name);
  out.set_description(s.description);
  internal::Export(T().scene, s.scene, out.mutable_scene());
  if (s.scene.kind == scenes::SceneKind::kArm) {
    internal::Export(T().arm, s.scene.arm, out.mutable_scene()->mutable_arm());
  } else {
    out.mutable_scene()->mutable_paper_mimo2();
  }
  internal::Export(T().faults, s.faults, out.mutable_faults());
  // Empty lists mean "none" here; say so, so that the scenario replays as overrides.
  out.mutable_faults()->set_clear_actuators(s.faults.actuators.empty());
  out.mutable_faults()->set_clear_disturbances(s.faults.disturbance.empty());
  out.mutable_faults()->set_clear_saturation_limits(s.faults.saturation.empty());
  scenes::ReferenceSpec reference = s.reference;
  if (reference.kind == scenes::ReferenceSpec::Kind::kSinusoid) {
    reference.position.clear();
    reference.velocity.clear();
    reference.acceleration.clear();
  } else {
    reference.sinusoids.clear();
  }
  internal::Export(T().reference, reference, out.mutable_reference());
  *out.mutable_controller() = ControllerToProto(s.controllers, s.controller);
  internal::Export(T().options, s.options, out.mutable_options());
  out.mutable_options()->set_chunk_samples(chunk_samples);
  return out;
}

v1::Preset PresetToProto(const scenes::Scenario& preset) {
  v1::Preset out;
  out.set_name(preset.name);
  out.set_description(preset.description);
  *out.mutable_scenario() = ScenarioToProto(preset, kDefaultChunkSamples);
  for (ControllerKind kind : controllers::kAllControllers) {
    *out.add_controllers() = ControllerToProto(preset.controllers, kind);
  }
  return out;
}

v1::ListControllersResponse DescribeControllers(const controllers::ControllerSet& defaults) {
  v1::ListControllersResponse out;
  for (const ControllerDoc& doc : kControllerDocs) {
    v1::ControllerInfo* info = out.add_controllers();
    info->set_name(std::string(controllers::ControllerName(doc.kind)));
    info->set_description(std::string(doc.description));
    VisitParams(doc.kind, defaults, [&](const auto& p, const auto& bindings) {
      for (const auto& b : bindings) {
        v1::ParamInfo* param = info->add_params();
        param->set_name(b.path);
        param->set_type(b.type);
        param->set_default_value(b.text(p));
        param->set_bounds(b.bounds);
        param->set_unit(b.unit);
        param->set_doc(b.doc);
        for (const std::string& c : b.choices) param->add_choices(c);
      }
    });
  }
  return out;
}

v1::EndReason EndReasonToProto(sim::EndReason reason) {
  switch (reason) {
    case sim::EndReason::kCompleted: return v1::END_REASON_COMPLETED;
    case sim::EndReason::kDiverged: return v1::END_REASON_DIVERGED;
    case sim::EndReason::kCancelled: return v1::END_REASON_CANCELLED;
  }
  return v1::END_REASON_UNSPECIFIED;
}

v1::RunSummary SummaryToProto(const sim::RunResult& result) {
  v1::RunSummary out;
  out.set_reason(EndReasonToProto(result.reason));
  out.set_detail(result.detail);
  out.set_diverged_signal(result.diverged_signal);
  out.set_end_time(result.end_time);
  out.set_steps(result.steps);
  out.set_samples(result.samples);
  out.set_wall_time_s(result.wall_time_s);
  if (std::isfinite(result.fault_time)) out.set_fault_time(result.fault_time);
  out.set_partial_metrics(result.reason != sim::EndReason::kCompleted);
  for (const auto& [name, value] : result.metrics.Named()) {
    if (!value.has_value()) continue;
    if (std::isfinite(*value)) {
      (*out.mutable_metrics())[std::string(name)] = *value;
    } else {
      (*out.mutable_undefined_metrics())[std::string(name)] =
          absl::StrCat("not finite (", *value, ") over [0, ", result.end_time, " s)",
                       result.reason == sim::EndReason::kDiverged ? ": the run diverged" : "");
    }
  }
  return out;
}

std::string RequestFieldPath(absl::string_view message) {
  constexpr std::string_view kActuators = "faults.actuators[";
  std::string out(message);
  const std::size_t at = out.find(kActuators);
  if (at == std::string::npos) return out;
  const std::size_t close = out.find(']', at + kActuators.size());
  if (close != std::string::npos && close + 1 < out.size() && out[close + 1] == '[') {
    out.insert(close + 1, ".segments");
  }
  return out;
}

}  // namespace armbench::server
