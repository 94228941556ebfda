#include "controllers/proposed_known.h"

#include <cassert>
#include <limits>

#include "base/check.h"

namespace armbench::controllers {
namespace {

constexpr StateInfo kProposedKnownStates[] = {
    {"s", Width::kPerJoint, {.position = 1, .time = -1}, StateKind::kDerived,
     "filtered error s = λ1·e + ė", StateRole::kSlidingVariable},
    {"theta_hat", Width::kScalar, {}, StateKind::kAdaptive,
     "estimate θ̂, θ̂̇ = σ2·φ²‖s‖²/(φ‖s‖ + ν(t)) (ru2)", StateRole::kAdaptiveGain},
};

}  // namespace

ProposedKnownParams SongHuangDefaults() {
  ProposedKnownParams p;
  p.nu.kind = NuKind::kConstant;  // ν(t) = 0.5, Section V-B comparison
  p.nu.nu0 = 0.5;
  p.core.include_s_term = false;  // α = I: no ½‖q̇‖‖s‖ term (Remark 7)
  return p;
}

absl::Status Validate(const ProposedKnownParams& p, const base::FieldPath& path) {
  using base::Check;
  for (absl::Status st :
       {Check::Positive(path.Field("k"), p.k), Check::Positive(path.Field("lambda1"), p.lambda1),
        Check::Positive(path.Field("sigma2"), p.sigma2),
        Check::NonNegative(path.Field("theta_hat0"), p.theta_hat0),  // (ru2): θ̂(0) ≥ 0
        Validate(p.nu, path.Field("nu"))}) {
    if (!st.ok()) return st;
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<ProposedKnown>> ProposedKnown::Create(const ProposedKnownParams& p,
                                                                     int m,
                                                                     const base::FieldPath& path) {
  if (absl::Status st = base::Check::AtLeast(base::FieldPath().Field("m"), m, 1); !st.ok()) {
    return st;
  }
  if (absl::Status st = Validate(p, path); !st.ok()) return st;
  return std::unique_ptr<ProposedKnown>(new ProposedKnown(p, m));
}

ProposedKnown::ProposedKnown(const ProposedKnownParams& p, int m)
    : p_(p), m_(m), theta_hat_(p.theta_hat0), e_(m), de_(m) {}

int ProposedKnown::dof() const { return m_; }

void ProposedKnown::reset() { theta_hat_ = p_.theta_hat0; }

std::span<const StateInfo> ProposedKnown::DeclaredStates() { return kProposedKnownStates; }
std::span<const StateInfo> ProposedKnown::states() const { return DeclaredStates(); }

void ProposedKnown::compute(const ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
                            std::span<double> states) {
  assert(static_cast<int>(states.size()) == StatesWidth(kProposedKnownStates, m_));
  Eigen::Map<Eigen::VectorXd> s(states.data(), m_);
  e_ = in.q - in.q_ref;       // e = q − q_d
  de_ = in.dq - in.dq_ref;    // ė = q̇ − q̇_d
  s = p_.lambda1 * e_ + de_;  // s = λ1·e + ė
  const double ns = s.norm();
  const double phi = CoreFunction(p_.core, p_.lambda1, in.q, in.dq, de_, s);  // (core)
  const double nu = Nu(p_.nu, in.t);
  const double den = phi * ns + nu;  // φ‖s‖ + ν(t); fraction terms → 0 when it vanishes
  const double ratio = den > 0.0 ? phi * phi / den : 0.0;
  u = -(p_.k + theta_hat_ * ratio) * s;  // u = −k·s − θ̂φ²s/(φ‖s‖ + ν)   (ru2)

  states[m_] = theta_hat_;  // its value at t, used for this u
  // One explicit Euler step of length h; h ≤ 0 or NaN leaves the states (θ̂ never decreases).
  if (h > 0.0) theta_hat_ += h * p_.sigma2 * ratio * ns * ns;  // θ̂̇ = σ2φ²‖s‖²/(φ‖s‖+ν)  (ru2)
}

}  // namespace armbench::controllers
