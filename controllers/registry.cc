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
/// the same path (config/translate.cc checks it against the descriptor).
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

// ---- Rows.

// A row of law P; `create(const P&, const LawContext&)` returns StatusOr<unique_ptr<Law>>.
template <class P, class Create>
ControllerRow Row(std::string name, std::string doc, P defaults, std::vector<ParamField> fields,
                  Create create) {
  ControllerRow row;
  row.name = std::move(name);
  row.doc = std::move(doc);
  row.defaults = Params(std::move(defaults));
  row.params = std::move(fields);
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
      ProposedParams{}, ProposedFields(),
      [](const ProposedParams& p, const LawContext& c) {
        return Proposed::Create(p, c.m, c.path);
      }));
  rows.back().states = Proposed::DeclaredStates();
  rows.push_back(Row<ProposedKnownParams>(
      "proposed_known", "known-direction law (ru2): u = −k·s − θ̂φ²s/(φ‖s‖+ν(t))",
      ProposedKnownParams{}, KnownDirectionFields(),
      [](const ProposedKnownParams& p, const LawContext& c) {
        return ProposedKnown::Create(p, c.m, c.path);
      }));
  rows.back().states = ProposedKnown::DeclaredStates();
  rows.push_back(Row<ProposedKnownParams>(
      "song_huang",
      "Song–Huang 2016 baseline: (ru2) with a constant ν and φ without the ½‖q̇‖‖s‖ term",
      SongHuangDefaults(), KnownDirectionFields(),
      [](const ProposedKnownParams& p, const LawContext& c) {
        return ProposedKnown::Create(p, c.m, c.path);
      }));
  rows.back().states = ProposedKnown::DeclaredStates();
  rows.push_back(Row<PdParams>("pd", "u = −kp·e − kd·ė", PdParams{},
                               GainFields<PdParams>("N·m/rad", "N·m·s/rad"),
                               [](const PdParams& p, const LawContext& c) {
                                 return Pd::Create(p, c.m, c.path);
                               }));
  rows.push_back(Row<ComputedTorqueParams>(
      "computed_torque",
      "u = M(q)(q̈_d − kp·e − kd·ė) + C(q,q̇)q̇ + G(q) from the nominal arm (arm scenes only)",
      ComputedTorqueParams{}, GainFields<ComputedTorqueParams>("1/s²", "1/s"),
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

ControllerConfig DefaultController() {
  const ControllerRow& row = Controllers().front();
  return {row.name, row.defaults};
}

}  // namespace armbench::controllers
