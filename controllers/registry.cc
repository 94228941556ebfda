#include "controllers/registry.h"

#include <string_view>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "controllers/core_function.h"
#include "controllers/nussbaum.h"
#include "controllers/open_loop.h"
#include "controllers/pd.h"
#include "controllers/proposed.h"
#include "controllers/proposed_known.h"
#include "controllers/sliding_mode.h"

/// "member", [](auto& p) -> auto& { return p.member; } — a field's path and accessor from one
/// member name (dotted for nested members), so the two cannot drift apart; the proto field has
/// the same path (server/translate.cc checks it against the descriptor).
#define ARMBENCH_PARAM(member) #member, [](auto& p) -> auto& { return p.member; }

namespace armbench::controllers {
namespace {

using base::Bound;

// ---- Field constructors: P is the law's parameter struct, `get` a stateless accessor that
// works on P& and const P& (ARMBENCH_PARAM writes it).

template <class P, class Get>
ParamField Real(std::string path, Get get, Bound bound, std::string unit, std::string doc) {
  ParamField f{std::move(path), ParamType::kDouble, bound, std::move(unit), std::move(doc), {},
               {}, {}, {}};
  f.get = [get](const Params& p) -> ParamValue { return get(p.As<P>()); };
  f.set = [get](Params& p, const ParamValue& v, const base::FieldPath&) {
    get(p.As<P>()) = std::get<double>(v);
    return absl::OkStatus();
  };
  return f;
}

template <class P, class Get>
ParamField Flag(std::string path, Get get, std::string doc) {
  ParamField f{std::move(path), ParamType::kBool, Bound::kFinite, "", std::move(doc), {}, {}, {},
               {}};
  f.get = [get](const Params& p) -> ParamValue { return get(p.As<P>()); };
  f.set = [get](Params& p, const ParamValue& v, const base::FieldPath&) {
    get(p.As<P>()) = std::get<bool>(v);
    return absl::OkStatus();
  };
  return f;
}

// A library enum E with its Name()/Parse() functions; `all` lists its values.
template <class P, class E, class Get, class NameFn, class ParseFn>
ParamField Choice(std::string path, Get get, std::initializer_list<E> all, NameFn name,
                  ParseFn parse, std::string doc) {
  std::vector<std::string> choices;
  for (E e : all) choices.emplace_back(name(e));
  ParamField f{std::move(path), ParamType::kChoice, Bound::kFinite, "", std::move(doc),
               std::move(choices), {}, {}, {}};
  f.get = [get, name](const Params& p) -> ParamValue {
    return std::string(name(get(p.As<P>())));
  };
  f.set = [get, parse, choices = f.choices](Params& p, const ParamValue& v,
                                            const base::FieldPath& at) -> absl::Status {
    auto parsed = parse(std::get<std::string>(v));
    if (!parsed.ok()) {
      return base::Check::Invalid(at, absl::StrCat("must be one of ", absl::StrJoin(choices, ", "),
                                                   ", got \"", std::get<std::string>(v), "\""));
    }
    get(p.As<P>()) = *parsed;
    return absl::OkStatus();
  };
  return f;
}

template <class P, class Get>
ParamField Expressions(std::string path, Get get, std::string doc) {
  ParamField f{std::move(path), ParamType::kExpressionList, Bound::kFinite, "", std::move(doc),
               {}, {}, {}, {}};
  f.get = [get](const Params& p) -> ParamValue { return get(p.As<P>()); };
  f.set = [get](Params& p, const ParamValue& v, const base::FieldPath&) {
    get(p.As<P>()) = std::get<std::vector<std::string>>(v);
    return absl::OkStatus();
  };
  return f;
}

// `field`, meaningful only when the choice field `choice` has one of `values`.
ParamField When(ParamField field, std::string choice, std::vector<std::string> values) {
  field.applies_when = ParamField::Condition{std::move(choice), std::move(values)};
  return field;
}

// ---- Shared blocks of fields.

template <class P>
void AddNu(std::vector<ParamField>& out) {
  out.push_back(Choice<P>(ARMBENCH_PARAM(nu.kind),
                          {NuKind::kExp, NuKind::kConstant, NuKind::kInverseSquare}, NuName,
                          ParseNuKind, "form of ν(t) in θ̂φ²s/(φ‖s‖+ν(t))"));
  out.push_back(Real<P>(ARMBENCH_PARAM(nu.nu0), Bound::kPositive, "", "ν(0)"));
  out.push_back(When(
      Real<P>(ARMBENCH_PARAM(nu.c), Bound::kPositive, "1/s", "decay rate c of ν0·exp(−c·t) (exp)"),
      "nu.kind", {std::string(NuName(NuKind::kExp))}));
}

template <class P>
void AddCore(std::vector<ParamField>& out) {
  out.push_back(Choice<P>(ARMBENCH_PARAM(core.kind),
                          {CoreFunctionKind::kRobot, CoreFunctionKind::kMimo}, CoreFunctionName,
                          ParseCoreFunctionKind,
                          "core function φ: robot (Section V) or mimo (Section IV)"));
  out.push_back(Flag<P>(ARMBENCH_PARAM(core.include_s_term),
                        "include the ½‖·‖‖s‖ term of φ (Remark 7)"));
}

std::vector<ParamField> ProposedFields() {
  using P = ProposedParams;
  std::vector<ParamField> out = {
      Real<P>(ARMBENCH_PARAM(k), Bound::kPositive, "", "robust gain k"),
      Real<P>(ARMBENCH_PARAM(lambda1), Bound::kPositive, "1/s", "filtered-error slope λ1"),
      Real<P>(ARMBENCH_PARAM(sigma1), Bound::kPositive, "", "Nussbaum adaptation rate σ1"),
      Real<P>(ARMBENCH_PARAM(sigma2), Bound::kPositive, "", "θ̂ adaptation rate σ2"),
      Real<P>(ARMBENCH_PARAM(zeta0), Bound::kNonNegative, "", "initial Nussbaum argument ζ(0)"),
      Real<P>(ARMBENCH_PARAM(theta_hat0), Bound::kNonNegative, "", "initial estimate θ̂(0)"),
      Choice<P>(ARMBENCH_PARAM(nussbaum.kind),
                {NussbaumKind::kExpSqCos, NussbaumKind::kZeta2Sin, NussbaumKind::kExpSin,
                 NussbaumKind::kExpSqSin},
                NussbaumName, ParseNussbaumKind, "Nussbaum function ħ(ζ)"),
      When(Real<P>(ARMBENCH_PARAM(nussbaum.a), Bound::kPositive, "",
                   "growth rate a of exp(a·ζ²) (exp_sq_cos)"),
           "nussbaum.kind", {std::string(NussbaumName(NussbaumKind::kExpSqCos))}),
      When(Real<P>(ARMBENCH_PARAM(nussbaum.b), Bound::kPositive, "",
                   "frequency b of cos(b·π·ζ) (exp_sq_cos)"),
           "nussbaum.kind", {std::string(NussbaumName(NussbaumKind::kExpSqCos))}),
  };
  AddNu<P>(out);
  AddCore<P>(out);
  return out;
}

std::vector<ParamField> KnownDirectionFields() {
  using P = ProposedKnownParams;
  std::vector<ParamField> out = {
      Real<P>(ARMBENCH_PARAM(k), Bound::kPositive, "", "robust gain k"),
      Real<P>(ARMBENCH_PARAM(lambda1), Bound::kPositive, "1/s", "filtered-error slope λ1"),
      Real<P>(ARMBENCH_PARAM(sigma2), Bound::kPositive, "", "θ̂ adaptation rate σ2"),
      Real<P>(ARMBENCH_PARAM(theta_hat0), Bound::kNonNegative, "", "initial estimate θ̂(0)"),
  };
  AddNu<P>(out);
  AddCore<P>(out);
  return out;
}

// PD and computed torque: the same two gains, in different units.
template <class P>
std::vector<ParamField> GainFields(std::string kp_unit, std::string kd_unit) {
  return {
      Real<P>(ARMBENCH_PARAM(kp), Bound::kPositive, std::move(kp_unit), "proportional gain kp"),
      Real<P>(ARMBENCH_PARAM(kd), Bound::kNonNegative, std::move(kd_unit), "derivative gain kd"),
  };
}

// ---- Preset tunings.

// The paper's tuning of the proposed law per preset. paper-arm3 (Section V-B: k = 100,
// σ1 = 0.1, λ1 = 20, ν = 0.5·e^(−0.5t), ħ = exp(0.07ζ²)cos(0.1πζ), θ̂(0) = 0; the paper gives no
// σ2 nor ζ(0) for the robot: 0.1 and 1 as in its Section IV example) is the library default.
std::vector<std::pair<std::string, ProposedParams>> ProposedTunings() {
  // Section IV-B: k = 100, σ1 = 1, σ2 = 0.1, λ1 = 10, ħ = exp(0.07ζ²)cos(0.1πζ),
  // ν = 0.5e^(−0.5t), ζ(0) = 1, θ̂(0) = 0, φ*_f = ‖x1‖‖x2‖ + ‖x2‖ + 1.
  ProposedParams mimo2;
  mimo2.k = 100.0;
  mimo2.sigma1 = 1.0;
  mimo2.sigma2 = 0.1;
  mimo2.lambda1 = 10.0;
  mimo2.zeta0 = 1.0;
  mimo2.theta_hat0 = 0.0;
  mimo2.core.kind = CoreFunctionKind::kMimo;
  // The URDF arms (scenes/presets.cc, docs/choices.md): a Nussbaum search from ζ(0) = 1 spins
  // their light wrists up and diverges; ζ(0) = 5.5 starts in the lobe ħ < 0 and σ1 = 0.01 keeps
  // it there; k = 50 with λ1 = 10 is stable on the Panda from dt = 5e-5 down.
  ProposedParams urdf_arm;
  urdf_arm.k = 50.0;
  urdf_arm.lambda1 = 10.0;
  urdf_arm.sigma1 = 0.01;
  urdf_arm.zeta0 = 5.5;
  urdf_arm.core.kind = CoreFunctionKind::kRobot;
  return {{"paper-arm3", ProposedParams{}}, {"paper-mimo2", mimo2},
          {"paper-mimo2-reversed", mimo2},  {"panda7-faults", urdf_arm},
          {"ur5-faults", urdf_arm}};
}

// Presets where the known-direction laws take their own k: without ħ they need k = 100 to hold
// the URDF arms' heavy shoulders (docs/choices.md).
constexpr std::pair<std::string_view, double> kKnownDirectionGains[] = {{"panda7-faults", 100.0},
                                                                       {"ur5-faults", 100.0}};

// The known-direction laws with the proposed law's k, λ1, σ2 and core form in every preset, so
// that a comparison changes one thing: proposed_known drops ħ (ru2), song_huang also takes
// ν = 0.5 constant and drops the ½‖q̇‖‖s‖ term (Remark 7).
std::vector<std::pair<std::string, ProposedKnownParams>> KnownDirectionTunings(
    const ProposedKnownParams& defaults) {
  std::vector<std::pair<std::string, ProposedKnownParams>> out;
  for (const auto& [preset, proposed] : ProposedTunings()) {
    ProposedKnownParams law = defaults;
    law.k = proposed.k;
    law.lambda1 = proposed.lambda1;
    law.sigma2 = proposed.sigma2;
    law.core.kind = proposed.core.kind;
    for (const auto& [name, k] : kKnownDirectionGains) {
      if (name == preset) law.k = k;
    }
    out.emplace_back(preset, law);
  }
  return out;
}

// ---- Rows.

// A row of law P; `create(const P&, const LawContext&)` returns StatusOr<unique_ptr<Law>>.
template <class P, class Create>
ControllerRow Row(std::string name, std::string doc, P defaults, std::vector<ParamField> fields,
                  std::vector<std::pair<std::string, P>> tunings, Create create) {
  ControllerRow row;
  row.name = std::move(name);
  row.doc = std::move(doc);
  row.defaults = Params(std::move(defaults));
  row.params = std::move(fields);
  for (auto& [preset, p] : tunings) row.tunings.push_back({preset, Params(std::move(p))});
  row.create = [create](const Params& p,
                        const LawContext& ctx) -> absl::StatusOr<std::unique_ptr<Controller>> {
    auto built = create(p.As<P>(), ctx);
    if (!built.ok()) return built.status();
    return std::unique_ptr<Controller>(*std::move(built));
  };
  return row;
}

std::vector<ControllerRow> BuildRegistry() {
  std::vector<ControllerRow> rows;
  rows.push_back(Row<ProposedParams>(
      "proposed",
      "unknown-direction law (fu2)/(fa2): u = ħ(ζ)·(k·s + θ̂φ²s/(φ‖s‖+ν(t))), ζ̇ = σ1·sᵀη",
      ProposedParams{}, ProposedFields(), ProposedTunings(),
      [](const ProposedParams& p, const LawContext& c) {
        return Proposed::Create(p, c.m, c.path);
      }));
  rows.back().states = Proposed::DeclaredStates();
  rows.push_back(Row<ProposedKnownParams>(
      "proposed_known", "known-direction law (ru2): u = −k·s − θ̂φ²s/(φ‖s‖+ν(t))",
      ProposedKnownParams{}, KnownDirectionFields(), KnownDirectionTunings(ProposedKnownParams{}),
      [](const ProposedKnownParams& p, const LawContext& c) {
        return ProposedKnown::Create(p, c.m, c.path);
      }));
  rows.back().states = ProposedKnown::DeclaredStates();
  rows.push_back(Row<ProposedKnownParams>(
      "song_huang",
      "Song–Huang 2016 baseline: (ru2) with a constant ν and φ without the ½‖q̇‖‖s‖ term",
      SongHuangDefaults(), KnownDirectionFields(), KnownDirectionTunings(SongHuangDefaults()),
      [](const ProposedKnownParams& p, const LawContext& c) {
        return ProposedKnown::Create(p, c.m, c.path);
      }));
  rows.back().states = ProposedKnown::DeclaredStates();
  rows.push_back(Row<PdParams>("pd", "u = −kp·e − kd·ė", PdParams{},
                               GainFields<PdParams>("N·m/rad", "N·m·s/rad"), {},
                               [](const PdParams& p, const LawContext& c) {
                                 return Pd::Create(p, c.m, c.path);
                               }));
  rows.push_back(Row<ComputedTorqueParams>(
      "computed_torque",
      "u = M(q)(q̈_d − kp·e − kd·ė) + C(q,q̇)q̇ + G(q) from the nominal arm (arm scenes only)",
      ComputedTorqueParams{}, GainFields<ComputedTorqueParams>("1/s²", "1/s"), {},
      [](const ComputedTorqueParams& p,
         const LawContext& c) -> absl::StatusOr<std::unique_ptr<ComputedTorque>> {
        if (c.nominal == nullptr) {
          return base::Check::Invalid(
              c.path, "needs an arm scene with a rigid-body model; this scene has none");
        }
        return ComputedTorque::Create(p, c.nominal, c.path);
      }));
  rows.push_back(Row<OpenLoopParams>(
      "open_loop", "u_i(t) given as one expression per joint (default: zero)", OpenLoopParams{},
      {Expressions<OpenLoopParams>(ARMBENCH_PARAM(torques),
                                   "u_i(t) per joint [N·m]; empty: zero torque")},
      {},
      [](const OpenLoopParams& p,
         const LawContext& c) -> absl::StatusOr<std::unique_ptr<OpenLoop>> {
        if (p.torques.empty()) return OpenLoop::Create(c.m);
        const base::FieldPath torques = c.path.Field("torques");
        if (absl::Status st = base::Check::Count(torques, p.torques.size(),
                                                 static_cast<std::size_t>(c.m), "one per joint");
            !st.ok()) {
          return st;
        }
        if (c.expressions == nullptr) {
          return base::Check::Invalid(torques, "no expression compiler to compile them");
        }
        auto profile = c.expressions->CompileTorques(p.torques, torques);
        if (!profile.ok()) return profile.status();
        return OpenLoop::Create(c.m, *std::move(profile));
      }));
  rows.push_back(Row<SlidingModeParams>(
      "sliding_mode",
      "Slotine–Li sliding mode with a boundary layer (Applied Nonlinear Control, ch. 7): "
      "u = M̂(q̈_d − λė) + Ĉq̇ + Ĝ − K·sat(s/Φ), s = ė + λe, on the nominal arm (arm scenes only)",
      SlidingModeParams{},
      {Real<SlidingModeParams>(ARMBENCH_PARAM(lambda), Bound::kPositive, "1/s",
                               "sliding-surface slope λ"),
       Real<SlidingModeParams>(ARMBENCH_PARAM(k), Bound::kPositive, "N·m", "switching gain K"),
       Real<SlidingModeParams>(ARMBENCH_PARAM(phi), Bound::kPositive, "rad/s",
                               "boundary-layer thickness Φ")},
      {},
      [](const SlidingModeParams& p, const LawContext& c) {
        return SlidingMode::Create(p, c.nominal, c.path);
      }));
  rows.back().states = SlidingMode::DeclaredStates();
  return rows;
}

}  // namespace

std::string ParamField::BoundText() const {
  switch (type) {
    case ParamType::kDouble: return std::string(base::BoundText(bound));
    case ParamType::kBool: return "true or false";
    case ParamType::kChoice: return absl::StrJoin(choices, ", ");
    case ParamType::kExpressionList: return "one per joint";
  }
  return "";
}

const Params& ControllerRow::Tuning(std::string_view preset) const {
  for (const PresetTuning& t : tunings) {
    if (t.preset == preset) return t.params;
  }
  return defaults;
}

const std::vector<ControllerRow>& Controllers() {
  static const std::vector<ControllerRow> rows = BuildRegistry();
  return rows;
}

absl::StatusOr<const ControllerRow*> FindController(std::string_view name,
                                                    const base::FieldPath& path) {
  std::vector<std::string_view> names;
  for (const ControllerRow& row : Controllers()) {
    if (row.name == name) return &row;
    names.push_back(row.name);
  }
  return base::Check::Invalid(
      path, absl::StrCat("unknown controller \"", base::ToAbsl(name), "\"; known: ",
                         absl::StrJoin(names, ", ", [](std::string* out, std::string_view n) {
                           absl::StrAppend(out, base::ToAbsl(n));
                         })));
}

ControllerConfig DefaultController(std::string_view preset) {
  const ControllerRow& row = Controllers().front();
  return {row.name, row.Tuning(preset)};
}

absl::StatusOr<ControllerConfig> TunedController(std::string_view name, std::string_view preset,
                                                 const base::FieldPath& path) {
  auto row = FindController(name, path);
  if (!row.ok()) return row.status();
  return ControllerConfig{(*row)->name, (*row)->Tuning(preset)};
}

}  // namespace armbench::controllers
