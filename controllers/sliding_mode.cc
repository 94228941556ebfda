#include "controllers/sliding_mode.h"

#include "base/check.h"

namespace armbench::controllers {
namespace {

constexpr StateInfo kSlidingModeStates[] = {
    {"s", Width::kPerJoint, {.position = 1, .time = -1}, StateKind::kDerived,
     "sliding variable s = ė + λ·e (Slotine & Li, Section 7.1)", StateRole::kSlidingVariable},
};

}  // namespace

absl::Status Validate(const SlidingModeParams& p, const base::FieldPath& path) {
  using base::Check;
  for (absl::Status st : {Check::Positive(path.Field("lambda"), p.lambda),
                          Check::Positive(path.Field("k"), p.k),
                          Check::Positive(path.Field("phi"), p.phi)}) {
    if (!st.ok()) return st;
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<SlidingMode>> SlidingMode::Create(const SlidingModeParams& p,
                                                                 const ArmModel* model,
                                                                 const base::FieldPath& path) {
  if (model == nullptr) {
    return base::Check::Invalid(path, "needs the plant's nominal rigid-body model (an arm scene); "
                                      "this plant has none");
  }
  if (absl::Status st = base::Check::AtLeast(base::FieldPath().Field("model").Field("dof"),
                                             model->dof(), 1);
      !st.ok()) {
    return st;
  }
  if (absl::Status st = Validate(p, path); !st.ok()) return st;
  return std::unique_ptr<SlidingMode>(new SlidingMode(p, model));
}

SlidingMode::SlidingMode(const SlidingModeParams& p, const ArmModel* model)
    : p_(p),
      model_(model),
      model_data_(model->MakeData()),
      de_(model->dof()),
      ddq_eq_(model->dof()) {}

int SlidingMode::dof() const { return model_->dof(); }

void SlidingMode::reset() {}

std::span<const StateInfo> SlidingMode::DeclaredStates() { return kSlidingModeStates; }
std::span<const StateInfo> SlidingMode::states() const { return DeclaredStates(); }

void SlidingMode::compute(const ControlInput& in, double /*h*/, Eigen::Ref<Eigen::VectorXd> u,
                          std::span<double> states) {
  Eigen::Map<Eigen::VectorXd> s(states.data(), static_cast<Eigen::Index>(states.size()));
  de_ = in.dq - in.dq_ref;                  // ė = q̇ − q̇_d
  s = de_ + p_.lambda * (in.q - in.q_ref);  // s = ė + λ·e (Section 7.1, n = 2)
  ddq_eq_ = in.ddq_ref - p_.lambda * de_;   // q̈_d − λ·ė: the nominal model's ṡ = 0
  // M̂(q)(q̈_d − λė) + Ĉ(q,q̇)q̇ + Ĝ(q) = InverseDynamics(q, q̇, q̈_d − λė).
  model_->InverseDynamics(*model_data_, in.q, in.dq, ddq_eq_, u);
  // − K·sat(s/Φ), sat(x) = x on [−1, 1], sign(x) outside: the boundary layer.
  u.array() -= p_.k * (s.array() / p_.phi).max(-1.0).min(1.0);
}

}  // namespace armbench::controllers
