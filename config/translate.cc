#include "config/translate.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iterator>
#include <map>
#include <optional>
#include <tuple>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "config/fault_proto.h"
#include "config/overrides.h"
#include "config/scenario_file.h"
#include "config/urdf_models.h"
#include "scenarios/presets.h"
#include "scenes/expression.h"

namespace armbench::config {
namespace {

using base::Check;
using base::FieldPath;

// ---- Small values ----------------------------------------------------------------------------

Eigen::Vector3d FromProto(const v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector4d FromProto(const v1::Quaternion& v) { return {v.x(), v.y(), v.z(), v.w()}; }
void ToProto(const Eigen::Vector3d& v, v1::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}
void ToProto(const Eigen::Vector4d& v, v1::Quaternion* out) {
  out->set_x(v[0]);
  out->set_y(v[1]);
  out->set_z(v[2]);
  out->set_w(v[3]);
}

Eigen::VectorXd FromProto(const google::protobuf::RepeatedField<double>& list) {
  return Eigen::Map<const Eigen::VectorXd>(list.data(), list.size());
}
void ToProto(const Eigen::VectorXd& v, google::protobuf::RepeatedField<double>* out) {
  out->Add(v.data(), v.data() + v.size());
}

// A list of expressions, each at most kMaxExpressionBytes.
absl::StatusOr<std::vector<std::string>> Expressions(
    const google::protobuf::RepeatedPtrField<std::string>& list, const FieldPath& path) {
  for (int i = 0; i < list.size(); ++i) {
    if (absl::Status s = CheckExpressionSize(path.Index(static_cast<std::size_t>(i)), list[i]);
        !s.ok()) {
      return s;
    }
  }
  return std::vector<std::string>(list.begin(), list.end());
}

// An expression list that, when non-empty, replaces `out`.
absl::Status ReplaceExpressions(const google::protobuf::RepeatedPtrField<std::string>& list,
                                const FieldPath& path, std::vector<std::string>& out) {
  if (list.empty()) return absl::OkStatus();
  auto parsed = Expressions(list, path);
  if (!parsed.ok()) return parsed.status();
  out = *std::move(parsed);
  return absl::OkStatus();
}

// ---- Scene -----------------------------------------------------------------------------------

void ApplyLink(const v1::Link& in, scenes::LinkSpec& out) {
  if (in.has_mass()) out.mass = in.mass();
  if (in.has_length()) out.length = in.length();
  if (in.has_com_offset()) out.com_offset = in.com_offset();
  if (in.has_inertia_diag()) out.inertia_diag = FromProto(in.inertia_diag());
  if (in.has_joint_axis()) out.joint_axis = FromProto(in.joint_axis());
}

void ApplyArm(const v1::ArmSpec& in, scenes::ArmSpec& out) {
  if (!in.links().empty()) {
    out.links.assign(static_cast<std::size_t>(in.links_size()), scenes::LinkSpec{});
    for (int i = 0; i < in.links_size(); ++i) ApplyLink(in.links(i), out.links[static_cast<std::size_t>(i)]);
  }
  if (in.has_base_position()) out.base_position = FromProto(in.base_position());
  if (in.has_base_orientation()) out.base_orientation = FromProto(in.base_orientation());
  if (in.has_gravity()) out.gravity = FromProto(in.gravity());
}

scenes::PayloadSpec PayloadFromProto(const v1::PayloadEvent& in) {
  scenes::PayloadSpec out;
  if (in.has_t()) out.t = in.t();
  if (in.has_mass()) out.mass = in.mass();
  out.com = FromProto(in.com());
  const Eigen::Vector3d diag = FromProto(in.inertia_diag());
  const v1::Vector3& products = in.inertia_products();  // x: Ixy, y: Ixz, z: Iyz
  out.inertia << diag.x(), products.x(), products.y(),  //
      products.x(), diag.y(), products.z(),             //
      products.y(), products.z(), diag.z();
  return out;
}

absl::Status ApplyScene(const v1::Scene& in, scenes::SceneSpec& out) {
  if (in.has_arm()) {
    out.kind = scenes::SceneKind::kArm;
    ApplyArm(in.arm(), out.arm);
  }
  if (in.has_paper_mimo2()) out.kind = scenes::SceneKind::kPaperMimo2;
  if (!in.q0().empty()) out.q0 = FromProto(in.q0());
  if (!in.dq0().empty()) out.dq0 = FromProto(in.dq0());
  if (in.clear_payloads() && in.payloads_size() > 0) {
    return Check::Invalid(FieldPath().Field("scene").Field("clear_payloads"),
                          "must be false when scene.payloads is given");
  }
  if (in.clear_payloads()) out.payloads.clear();
  if (in.payloads_size() > 0) {
    out.payloads.clear();
    for (const v1::PayloadEvent& p : in.payloads()) out.payloads.push_back(PayloadFromProto(p));
  }
  return absl::OkStatus();
}

void SceneToProto(const scenes::SceneSpec& in, v1::Scene* out) {
  if (in.kind == scenes::SceneKind::kArm) {
    v1::ArmSpec* arm = out->mutable_arm();
    for (const scenes::LinkSpec& link : in.arm.links) {
      v1::Link* l = arm->add_links();
      l->set_mass(link.mass);
      l->set_length(link.length);
      l->set_com_offset(link.com_offset);
      ToProto(link.inertia_diag, l->mutable_inertia_diag());
      ToProto(link.joint_axis, l->mutable_joint_axis());
    }
    ToProto(in.arm.base_position, arm->mutable_base_position());
    ToProto(in.arm.base_orientation, arm->mutable_base_orientation());
    ToProto(in.arm.gravity, arm->mutable_gravity());
    ExportArmDescription(in.arm, arm);
  } else {
    out->mutable_paper_mimo2();
  }
  ToProto(in.q0, out->mutable_q0());
  ToProto(in.dq0, out->mutable_dq0());
  for (const scenes::PayloadSpec& p : in.payloads) {
    v1::PayloadEvent* event = out->add_payloads();
    event->set_t(p.t);
    event->set_mass(p.mass);
    ToProto(p.com, event->mutable_com());
    ToProto(Eigen::Vector3d(p.inertia.diagonal()), event->mutable_inertia_diag());
    ToProto(Eigen::Vector3d(p.inertia(0, 1), p.inertia(0, 2), p.inertia(1, 2)),
            event->mutable_inertia_products());
  }
  // An empty list means "none" here; say so, so that the scenario replays as overrides.
  out->set_clear_payloads(in.payloads.empty());
}

// ---- Faults ----------------------------------------------------------------------------------

absl::Status ApplySegment(const v1::FaultSegment& in, const FieldPath& path,
                          scenes::FaultSegment& out) {
  if (in.has_t_start()) out.t_start = in.t_start();
  if (in.has_t_end()) out.t_end = in.t_end();
  for (const auto& [text, name, field] : {std::tuple{&in.rho(), "rho", &out.rho},
                                          std::tuple{&in.epsilon(), "epsilon", &out.epsilon}}) {
    if (text->empty()) continue;  // the proto's empty string means unset
    if (absl::Status s = CheckExpressionSize(path.Field(name), *text); !s.ok()) return s;
    *field = *text;
  }
  return absl::OkStatus();
}

absl::Status ApplyFaults(const v1::FaultScenario& in, const FieldPath& path,
                         scenes::FaultScenarioSpec& out) {
  for (const auto& [clear, flag, given, list] :
       {std::tuple{in.clear_actuators(), "clear_actuators", in.actuators_size(), "actuators"},
        std::tuple{in.clear_disturbances(), "clear_disturbances", in.disturbances_size(),
                   "disturbances"},
        std::tuple{in.clear_saturation_limits(), "clear_saturation_limits",
                   in.saturation_limits_size(), "saturation_limits"},
        std::tuple{in.clear_actuator_faults(), "clear_actuator_faults",
                   in.actuator_faults_size(), "actuator_faults"},
        std::tuple{in.clear_sensor_faults(), "clear_sensor_faults", in.sensor_faults_size(),
                   "sensor_faults"}}) {
    if (clear && given > 0) {
      return Check::Invalid(path.Field(flag),
                            absl::StrCat("must be false when ", path.Field(list).str(),
                                         " is given"));
    }
  }
  if (in.clear_actuators()) out.actuators.clear();
  if (in.clear_disturbances()) out.disturbances.clear();
  if (in.clear_saturation_limits()) out.saturation_limits.clear();
  if (in.clear_actuator_faults()) out.actuator_faults.clear();
  if (in.clear_sensor_faults()) out.sensor_faults.clear();
  if (!in.actuator_faults().empty()) {
    if (absl::Status s = ApplyActuatorFaults(in.actuator_faults(), path.Field("actuator_faults"),
                                             out.actuator_faults);
        !s.ok()) {
      return s;
    }
  }
  if (!in.sensor_faults().empty()) {
    if (absl::Status s = ApplySensorFaults(in.sensor_faults(), path.Field("sensor_faults"),
                                           out.sensor_faults);
        !s.ok()) {
      return s;
    }
  }

  switch (in.polarity()) {
    case v1::POLARITY_UNSPECIFIED: break;
    case v1::POLARITY_POSITIVE: out.polarity = 1.0; break;
    case v1::POLARITY_NEGATIVE: out.polarity = -1.0; break;
    default:
      return Check::Invalid(path.Field("polarity"),
                            absl::StrCat("unknown value ", static_cast<int>(in.polarity())));
  }
  if (!in.actuators().empty()) {
    std::vector<scenes::ActuatorFaults> actuators(static_cast<std::size_t>(in.actuators_size()));
    for (int a = 0; a < in.actuators_size(); ++a) {
      const auto ia = static_cast<std::size_t>(a);
      const FieldPath segments = path.Field("actuators").Index(ia).Field("segments");
      const v1::ActuatorFaults& faults = in.actuators(a);
      actuators[ia].segments.assign(static_cast<std::size_t>(faults.segments_size()), {});
      for (int j = 0; j < faults.segments_size(); ++j) {
        const auto ij = static_cast<std::size_t>(j);
        if (absl::Status s = ApplySegment(faults.segments(j), segments.Index(ij),
                                          actuators[ia].segments[ij]);
            !s.ok()) {
          return s;
        }
      }
    }
    out.actuators = std::move(actuators);
  }
  if (absl::Status s =
          ReplaceExpressions(in.disturbances(), path.Field("disturbances"), out.disturbances);
      !s.ok()) {
    return s;
  }
  if (!in.saturation_limits().empty()) {
    out.saturation_limits.assign(in.saturation_limits().begin(), in.saturation_limits().end());
  }
  return absl::OkStatus();
}

void FaultsToProto(const scenes::FaultScenarioSpec& in, v1::FaultScenario* out) {
  out->set_polarity(in.polarity < 0 ? v1::POLARITY_NEGATIVE : v1::POLARITY_POSITIVE);
  for (const scenes::ActuatorFaults& actuator : in.actuators) {
    v1::ActuatorFaults* a = out->add_actuators();
    for (const scenes::FaultSegment& segment : actuator.segments) {
      v1::FaultSegment* s = a->add_segments();
      s->set_t_start(segment.t_start);
      if (std::isfinite(segment.t_end)) s->set_t_end(segment.t_end);  // unset: forever
      s->set_rho(segment.rho);
      s->set_epsilon(segment.epsilon);
    }
  }
  for (const std::string& d : in.disturbances) out->add_disturbances(d);
  out->mutable_saturation_limits()->Add(in.saturation_limits.begin(), in.saturation_limits.end());
  // Empty lists mean "none" here; say so, so that the scenario replays as overrides.
  out->set_clear_actuators(in.actuators.empty());
  out->set_clear_disturbances(in.disturbances.empty());
  out->set_clear_saturation_limits(in.saturation_limits.empty());
  ActuatorFaultsToProto(in.actuator_faults, out->mutable_actuator_faults());
  SensorFaultsToProto(in.sensor_faults, out->mutable_sensor_faults());
  out->set_clear_actuator_faults(in.actuator_faults.empty());
  out->set_clear_sensor_faults(in.sensor_faults.empty());
}

// ---- Reference -------------------------------------------------------------------------------

absl::Status ApplyReference(const v1::Reference& in, const FieldPath& path,
                            scenes::ReferenceSpec& out) {
  const bool sinusoids = !in.sinusoids().empty();
  const bool expressions =
      in.positions_size() + in.velocities_size() + in.accelerations_size() > 0;
  if (sinusoids && expressions) {
    return Check::Invalid(path,
                          "give either sinusoids or positions/velocities/accelerations, not both");
  }
  if (sinusoids) {
    out = scenes::ReferenceSpec{};
    for (const v1::Sinusoid& s : in.sinusoids()) {
      scenes::Sinusoid sinusoid;
      sinusoid.offset = s.offset();
      sinusoid.amplitude = s.amplitude();
      if (s.has_omega()) sinusoid.omega = s.omega();
      sinusoid.phase = s.phase();
      out.sinusoids.push_back(sinusoid);
    }
  }
  if (expressions) {
    out = scenes::ReferenceSpec{};
    out.kind = scenes::ReferenceSpec::Kind::kExpression;
    for (const auto& [list, name, field] :
         {std::tuple{&in.positions(), "positions", &out.positions},
          std::tuple{&in.velocities(), "velocities", &out.velocities},
          std::tuple{&in.accelerations(), "accelerations", &out.accelerations}}) {
      if (absl::Status s = ReplaceExpressions(*list, path.Field(name), *field); !s.ok()) return s;
    }
  }
  return absl::OkStatus();
}

void ReferenceToProto(const scenes::ReferenceSpec& in, v1::Reference* out) {
  if (in.kind == scenes::ReferenceSpec::Kind::kSinusoid) {
    for (const scenes::Sinusoid& s : in.sinusoids) {
      v1::Sinusoid* p = out->add_sinusoids();
      p->set_offset(s.offset);
      p->set_amplitude(s.amplitude);
      p->set_omega(s.omega);
      p->set_phase(s.phase);
    }
    return;
  }
  for (const std::string& x : in.positions) out->add_positions(x);
  for (const std::string& x : in.velocities) out->add_velocities(x);
  for (const std::string& x : in.accelerations) out->add_accelerations(x);
}

// ---- Options ---------------------------------------------------------------------------------

absl::Status ApplyControllability(const v1::Controllability& in, const FieldPath& path,
                                  scenarios::ControllabilitySpec& out) {
  switch (in.alpha()) {
    case v1::ALPHA_KIND_UNSPECIFIED: break;
    case v1::ALPHA_KIND_OFF: out.alpha = scenarios::AlphaKind::kOff; break;
    case v1::ALPHA_KIND_IDENTITY: out.alpha = scenarios::AlphaKind::kIdentity; break;
    case v1::ALPHA_KIND_RHO: out.alpha = scenarios::AlphaKind::kRho; break;
    case v1::ALPHA_KIND_INERTIA: out.alpha = scenarios::AlphaKind::kInertia; break;
    case v1::ALPHA_KIND_MATRIX: out.alpha = scenarios::AlphaKind::kMatrix; break;
    default:
      return Check::Invalid(path.Field("alpha"),
                            absl::StrCat("unknown value ", static_cast<int>(in.alpha())));
  }
  return ReplaceExpressions(in.alpha_entries(), path.Field("alpha_entries"), out.alpha_entries);
}

v1::AlphaKind AlphaToProto(scenarios::AlphaKind kind) {
  switch (kind) {
    case scenarios::AlphaKind::kOff: return v1::ALPHA_KIND_OFF;
    case scenarios::AlphaKind::kIdentity: return v1::ALPHA_KIND_IDENTITY;
    case scenarios::AlphaKind::kRho: return v1::ALPHA_KIND_RHO;
    case scenarios::AlphaKind::kInertia: return v1::ALPHA_KIND_INERTIA;
    case scenarios::AlphaKind::kMatrix: return v1::ALPHA_KIND_MATRIX;
  }
  return v1::ALPHA_KIND_UNSPECIFIED;
}

absl::Status ApplyOptions(const v1::RunOptions& in, scenarios::RunOptions& out) {
  if (in.has_confirm_divergence()) out.confirm_divergence = in.confirm_divergence();
  if (in.has_controllability()) {
    if (absl::Status s = ApplyControllability(
            in.controllability(), FieldPath().Field("options").Field("controllability"),
            out.controllability);
        !s.ok()) {
      return s;
    }
  }
  if (in.has_dt()) out.dt = in.dt();
  if (in.has_control_period()) out.control_period = in.control_period();
  if (in.has_duration()) out.duration = in.duration();
  if (in.has_decimation()) out.decimation = in.decimation();
  if (in.has_max_joint_velocity()) out.max_joint_velocity = in.max_joint_velocity();
  if (in.has_settle_band()) out.settle_band = in.settle_band();
  return absl::OkStatus();
}

void OptionsToProto(const scenarios::RunOptions& in, int chunk_samples, v1::RunOptions* out) {
  out->set_dt(in.dt);
  out->set_control_period(in.control_period);
  if (std::isfinite(in.duration)) out->set_duration(in.duration);
  out->set_decimation(in.decimation);
  out->set_chunk_samples(chunk_samples);
  out->set_max_joint_velocity(in.max_joint_velocity);
  out->set_settle_band(in.settle_band);
  out->mutable_controllability()->set_alpha(AlphaToProto(in.controllability.alpha));
  for (const std::string& x : in.controllability.alpha_entries) {
    out->mutable_controllability()->add_alpha_entries(x);
  }
  out->set_confirm_divergence(in.confirm_divergence);
}

// ---- Parameters and bindings ------------------------------------------------------------------

// A parameter's name: an identifier that is none of the expressions' variables.
absl::Status CheckParamName(const FieldPath& path, const std::string& name) {
  const auto identifier_char = [](char c) { return absl::ascii_isalnum(c) || c == '_'; };
  const bool identifier = !name.empty() && name.size() <= kMaxParamNameBytes &&
                          (absl::ascii_isalpha(name[0]) || name[0] == '_') &&
                          std::all_of(name.begin(), name.end(), identifier_char);
  if (!identifier) {
    return Check::Invalid(path, absl::StrCat("a parameter's name must be an identifier "
                                             "([A-Za-z_][A-Za-z0-9_]*, <= ",
                                             kMaxParamNameBytes, " bytes), got '", name, "'"));
  }
  const auto digits_after = [&](std::size_t n) {
    return name.size() > n &&
           std::all_of(name.begin() + static_cast<std::ptrdiff_t>(n), name.end(),
                       [](char c) { return absl::ascii_isdigit(c); });
  };
  if (name == "t" || (name[0] == 'q' && digits_after(1)) ||
      (name.rfind("dq", 0) == 0 && digits_after(2))) {
    return Check::Invalid(path, absl::StrCat("'", name,
                                             "' is a variable of the expressions (t, q<i>, "
                                             "dq<i>), not a parameter name"));
  }
  return absl::OkStatus();
}

// The text of the value at `path` in `tree`; nullopt when the path reaches no value (a list too
// short for its index: the request removed the element; an empty list is left out of the tree).
std::optional<std::string> ValueAt(const YAML::Node& tree, const std::vector<std::string>& path) {
  // yaml-cpp nodes are references: `node = child` would write into the tree, reset() moves.
  YAML::Node node;
  node.reset(tree);
  for (const std::string& key : path) {
    const YAML::Node& here = node;
    if (here.IsSequence()) {
      std::size_t index = 0;
      const auto [end, ec] = std::from_chars(key.data(), key.data() + key.size(), index);
      if (ec != std::errc() || end != key.data() + key.size() || index >= here.size()) {
        return std::nullopt;
      }
      node.reset(here[index]);
    } else if (here.IsMap() && here[key].IsDefined()) {
      node.reset(here[key]);
    } else {
      return std::nullopt;
    }
  }
  return node.IsScalar() ? std::optional<std::string>(node.Scalar()) : std::nullopt;
}

absl::Status MergeParams(const ProtoParams& params, const ProtoBindings& bindings,
                         scenarios::Scenario& s) {
  // Sorted, so that the first bad entry reported does not depend on the map's order.
  const std::map<std::string, double> given(params.begin(), params.end());
  for (const auto& [name, value] : given) {
    const FieldPath at = FieldPath().Field("params").Field(name);
    if (absl::Status st = CheckParamName(at, name); !st.ok()) return st;
    if (absl::Status st = Check::Finite(at, value); !st.ok()) return st;
    s.params[name] = value;
  }
  for (const auto& [path, expression] : bindings) {
    if (expression.empty()) {
      s.bindings.erase(path);
    } else {
      s.bindings[path] = expression;
    }
  }
  return absl::OkStatus();
}

// The bound fields take their expressions' values: the resolved scenario as a tree, each binding
// applied as a `set` entry would be, then the tree translated back (scene, faults, reference and
// options; the law and the rest stay as they are).
// A binding of the request's own must name a field that exists; a preset's lapses (and leaves
// the resolved scenario's bindings) where the request removed its field (a list it cleared or
// shortened) or gave the field a value of its own (a list of its own, with other times).
absl::Status ApplyBindings(std::string_view preset, const ProtoBindings& requested,
                           scenarios::Scenario& s) {
  if (s.bindings.empty()) return absl::OkStatus();
  YAML::Node preset_tree;  // the preset's own values, read at the first binding of the preset's
  bool preset_read = false;
  scenes::ExpressionContext context(0);
  context.SetConstants(s.params);
  auto tree = MessageToYaml(ScenarioToProto(s, kDefaultChunkSamples));
  if (!tree.ok()) return tree.status();
  std::vector<std::string> lapsed;
  for (const auto& [path, expression] : s.bindings) {
    const std::string label = absl::StrCat("bindings[", path, "]");
    if (!requested.contains(path)) {
      auto where = ParseSetOverride(absl::StrCat(path, "="), label);
      if (!where.ok()) return where.status();
      if (!preset_read && !preset.empty()) {
        auto own = scenarios::FindPreset(preset);
        if (!own.ok()) return own.status();
        auto own_tree = MessageToYaml(ScenarioToProto(*own, kDefaultChunkSamples));
        if (!own_tree.ok()) return own_tree.status();
        preset_tree = *std::move(own_tree);
        preset_read = true;
      }
      const std::optional<std::string> now = ValueAt(*tree, where->path);
      const std::optional<std::string> own = ValueAt(preset_tree, where->path);
      if (!now || (own && *own != *now)) {
        lapsed.push_back(path);
        continue;
      }
    }
    auto id = context.Compile(expression, label);
    if (!id.ok()) return id.status();
    if (context.UsesTime(*id)) {
      return absl::InvalidArgumentError(absl::StrCat(
          label, ": must be an expression of the params alone (it is evaluated once, before "
                 "the run), got '", expression, "'"));
    }
    const double value = context.Evaluate(*id);
    if (!std::isfinite(value)) {
      return absl::InvalidArgumentError(absl::StrCat(label, ": '", expression,
                                                     "' must be finite, got ",
                                                     base::Shortest(value)));
    }
    auto set = ParseSetOverride(absl::StrCat(path, "=", base::Shortest(value)), label);
    if (!set.ok()) return set.status();
    static constexpr std::string_view kBindable[] = {"scene", "faults", "reference", "options"};
    if (std::find(std::begin(kBindable), std::end(kBindable), set->path.front()) ==
        std::end(kBindable)) {
      return absl::InvalidArgumentError(absl::StrCat(
          label, ": binds a field of scene, faults, reference or options, got '", path, "'"));
    }
    if (absl::Status st = ApplySetOverride(*tree, *set); !st.ok()) return st;
  }
  for (const std::string& path : lapsed) s.bindings.erase(path);
  v1::Scenario bound;
  if (absl::Status st = YamlToMessage(*tree, &bound, "bindings"); !st.ok()) return st;
  auto again = ResolveScenario("", bound.scene(), bound.faults(), bound.reference(),
                               bound.options());
  if (!again.ok()) return again.status();
  s.scene = std::move(again->scenario.scene);
  s.faults = std::move(again->scenario.faults);
  s.reference = std::move(again->scenario.reference);
  s.options = std::move(again->scenario.options);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<ResolvedRun> ResolveScenario(std::string_view preset, const v1::Scene& scene,
                                            const v1::FaultScenario& faults,
                                            const v1::Reference& reference,
                                            const v1::RunOptions& options,
                                            const ProtoParams& params,
                                            const ProtoBindings& bindings) {
  ResolvedRun run;
  if (!preset.empty()) {
    auto found = scenarios::FindPreset(preset);
    if (!found.ok()) return found.status();
    run.scenario = *std::move(found);
  }
  scenarios::Scenario& s = run.scenario;
  // The arm's description (links, urdf or model) first: config/urdf_models.h.
  if (absl::Status st = ApplyArmDescription(scene.arm(), &s.scene.arm); !st.ok()) return st;
  if (absl::Status st = ApplyScene(scene, s.scene); !st.ok()) return st;
  if (absl::Status st = ApplyFaults(faults, FieldPath().Field("faults"), s.faults); !st.ok()) {
    return st;
  }
  if (absl::Status st = ApplyReference(reference, FieldPath().Field("reference"), s.reference);
      !st.ok()) {
    return st;
  }
  if (absl::Status st = ApplyOptions(options, s.options); !st.ok()) return st;
  if (options.has_chunk_samples()) {
    if (absl::Status st = Check::AtLeast(FieldPath().Field("options").Field("chunk_samples"),
                                         options.chunk_samples(), 1);
        !st.ok()) {
      return st;
    }
    run.chunk_samples = options.chunk_samples();
  }
  if (absl::Status st = MergeParams(params, bindings, s); !st.ok()) return st;
  if (absl::Status st = ApplyBindings(preset, bindings, s); !st.ok()) return st;
  return run;
}

bool HasController(const v1::Controller& controller) {
  return controller.params_case() != v1::Controller::PARAMS_NOT_SET;
}

absl::Status ApplyController(const v1::Controller& controller, const FieldPath& path,
                             scenarios::Scenario* scenario) {
  const google::protobuf::Reflection* r = controller.GetReflection();
  const google::protobuf::FieldDescriptor* field = r->GetOneofFieldDescriptor(
      controller, v1::Controller::descriptor()->FindOneofByName("params"));
  if (field == nullptr) return absl::OkStatus();
  auto row = controllers::FindController(field->name(), path);
  if (!row.ok()) return row.status();
  if (scenario->controller.name != (*row)->name) {
    scenario->controller = {(*row)->name, scenarios::Tuning(**row, scenario->name)};
  }
  return ApplyParams(**row, r->GetMessage(controller, field), path.Field((*row)->name),
                     scenario->controller.params);
}

v1::Scenario ScenarioToProto(const scenarios::Scenario& s, int chunk_samples) {
  v1::Scenario out;
  out.set_preset(s.name);
  out.set_description(s.description);
  SceneToProto(s.scene, out.mutable_scene());
  FaultsToProto(s.faults, out.mutable_faults());
  ReferenceToProto(s.reference, out.mutable_reference());
  *out.mutable_controller() = ControllerToProto(s.controller);
  OptionsToProto(s.options, chunk_samples, out.mutable_options());
  out.mutable_params()->insert(s.params.begin(), s.params.end());
  out.mutable_bindings()->insert(s.bindings.begin(), s.bindings.end());
  return out;
}

v1::Preset PresetToProto(const scenarios::Scenario& preset) {
  v1::Preset out;
  out.set_name(preset.name);
  out.set_description(preset.description);
  *out.mutable_scenario() = ScenarioToProto(preset, kDefaultChunkSamples);
  for (const controllers::ControllerRow& row : controllers::Controllers()) {
    *out.add_controllers() = ControllerToProto({row.name, scenarios::Tuning(row, preset.name)});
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

std::string EndReasonName(v1::EndReason reason) {
  std::string name = v1::EndReason_Name(reason);
  constexpr std::string_view kPrefix = "END_REASON_";
  if (name.starts_with(kPrefix)) name = name.substr(kPrefix.size());
  return absl::AsciiStrToLower(name);
}

v1::RunSummary SummaryToProto(const sim::RunResult& result) {
  v1::RunSummary out;
  out.set_reason(EndReasonToProto(result.reason));
  out.set_detail(result.detail);
  out.set_diverged_signal(result.diverged_signal);
  out.set_end_time(result.end_time);
  out.set_steps(result.steps);
  out.set_samples(result.samples);
  out.set_tail_samples(result.tail_samples);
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
  if (result.reason == sim::EndReason::kDiverged) {
    out.set_cause(std::string(sim::DivergenceCauseName(result.cause)));
  }
  return out;
}

}  // namespace armbench::config
