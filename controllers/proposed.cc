#include "controllers/proposed.h"

#include <cassert>
#include <cmath>
#include <limits>
#include <string>

#include "absl/strings/str_cat.h"
#include "base/check.h"

namespace armbench::controllers {
namespace {

constexpr StateInfo kProposedStates[] = {
    {"s", Width::kPerJoint, {.position = 1, .time = -1}, StateKind::kDerived,
     "filtered error s = λ1·e + ė (z)", StateRole::kSlidingVariable},
    {"zeta", Width::kScalar, {}, StateKind::kAdaptive,
     "Nussbaum argument ζ, ζ̇ = σ1·sᵀη (fa2)", StateRole::kNussbaumArgument},
    {"theta_hat", Width::kScalar, {}, StateKind::kAdaptive,
     "estimate θ̂, θ̂̇ = σ2·φ²‖s‖²/(φ‖s‖ + ν(t)) (fa2)", StateRole::kAdaptiveGain},
    {"hbar", Width::kScalar, {}, StateKind::kDerived, "Nussbaum gain ħ(ζ) in u = ħ(ζ)·η (fu2)",
     StateRole::kNussbaumGain},
};

}  // namespace

absl::Status Validate(const ProposedParams& p, const base::FieldPath& path) {
  using base::Check;
  for (absl::Status st :
       {Check::Positive(path.Field("k"), p.k), Check::Positive(path.Field("lambda1"), p.lambda1),
        Check::Positive(path.Field("sigma1"), p.sigma1),
        Check::Positive(path.Field("sigma2"), p.sigma2),
        Check::NonNegative(path.Field("zeta0"), p.zeta0),
        Check::NonNegative(path.Field("theta_hat0"), p.theta_hat0),  // (fa2): θ̂(0) ≥ 0
        Validate(p.nussbaum, path.Field("nussbaum")), Validate(p.nu, path.Field("nu"))}) {
    if (!st.ok()) return st;
  }
  // (fu2) at t = 0: a gain that overflows already at ζ(0) is an input, not a divergence.
  if (const double hbar0 = NussbaumGain(p.nussbaum, p.zeta0); !std::isfinite(hbar0)) {
    return Check::Invalid(
        path.Field("zeta0"),
        absl::StrCat("the Nussbaum gain hbar(zeta0) = ", hbar0, " is not finite at zeta0 = ",
                     p.zeta0, " (nussbaum ", std::string(NussbaumName(p.nussbaum.kind)), ", a = ",
                     p.nussbaum.a, ", b = ", p.nussbaum.b, ")"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<Proposed>> Proposed::Create(const ProposedParams& p, int m,
                                                            const base::FieldPath& path) {
  if (absl::Status st = base::Check::AtLeast(base::FieldPath().Field("m"), m, 1); !st.ok()) {
    return st;
  }
  if (absl::Status st = Validate(p, path); !st.ok()) return st;
  return std::unique_ptr<Proposed>(new Proposed(p, m));
}

Proposed::Proposed(const ProposedParams& p, int m)
    : p_(p),
      m_(m),
      zeta_(p.zeta0),
      theta_hat_(p.theta_hat0),
      e_(m),
      de_(m) {}

int Proposed::dof() const { return m_; }

void Proposed::reset() {
  zeta_ = p_.zeta0;
  theta_hat_ = p_.theta_hat0;
}

std::span<const StateInfo> Proposed::DeclaredStates() { return kProposedStates; }
std::span<const StateInfo> Proposed::states() const { return DeclaredStates(); }

void Proposed::compute(const ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
                       std::span<double> states) {
  assert(static_cast<int>(states.size()) == StatesWidth(kProposedStates, m_));
  Eigen::Map<Eigen::VectorXd> s(states.data(), m_);
  e_ = in.q - in.q_ref;       // e = q − q_d
  de_ = in.dq - in.dq_ref;    // ė = q̇ − q̇_d
  s = p_.lambda1 * e_ + de_;  // (z) with n = 2: s = λ1·e + ė
  const double ns = s.norm();
  const double phi = CoreFunction(p_.core, p_.lambda1, in.q, in.dq, de_, s);  // (core)
  const double nu = Nu(p_.nu, in.t);
  const double den = phi * ns + nu;  // φ‖s‖ + ν(t)
  // φ²/(φ‖s‖ + ν); when the denominator vanishes (s = 0, ν = 0) the fraction terms of (fu2) and
  // (fa2) are taken as their limit 0.
  const double ratio = den > 0.0 ? phi * phi / den : 0.0;
  const double gain = p_.k + theta_hat_ * ratio;  // η = gain·s          (fu2)
  const double hbar = NussbaumGain(p_.nussbaum, zeta_);
  u = (hbar * gain) * s;  // u = ħ(ζ)·η   (fu2)

  states[m_] = zeta_;  // the states used for this u: their values at t
  states[m_ + 1] = theta_hat_;
  states[m_ + 2] = hbar;
  // One explicit Euler step of length h; h ≤ 0 or NaN leaves the states (θ̂ never decreases).
  if (h > 0.0) {
    const double ns2 = ns * ns;
    zeta_ += h * p_.sigma1 * gain * ns2;  // ζ̇ = σ1·sᵀη = σ1·gain·‖s‖²       (fa2)
    theta_hat_ += h * p_.sigma2 * ratio * ns2;  // θ̂̇ = σ2·φ²‖s‖²/(φ‖s‖ + ν) ≥ 0     (fa2)
  }
}

}  // namespace armbench::controllers
