#include "sim/divergence.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace armbench::sim {
namespace {
constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
// Fraction of the window's ticks with u_a pinned from which saturation is the cause.
constexpr double kPinnedFraction = 0.5;
}  // namespace

std::string_view DivergenceCauseName(DivergenceCause cause) {
  switch (cause) {
    case DivergenceCause::kNone: return "unidentified";
    case DivergenceCause::kReversedPolarity: return "reversed polarity";
    case DivergenceCause::kAssumption: return "controllability assumption";
    case DivergenceCause::kSaturation: return "saturation wind-up";
    case DivergenceCause::kNussbaumLobe: return "Nussbaum lobe";
    case DivergenceCause::kStep: return "step";
    case DivergenceCause::kHold: return "control period";
  }
  return "unidentified";
}

DivergenceWatch::DivergenceWatch(int m, DivergenceSetting setting,
                                 std::span<const controllers::StateInfo> states)
    : m_(m),
      setting_(std::move(setting)),
      bucket_length_(kWindow / kBuckets),
      g_(Eigen::MatrixXd::Zero(m, m)),
      grho_(Eigen::MatrixXd::Zero(m, m)),
      gram_(Eigen::MatrixXd::Zero(m, m)),
      solver_(m) {
  int offset = 0;
  for (const controllers::StateInfo& s : states) {
    const bool scalar = s.width == controllers::Width::kScalar;
    using controllers::StateRole;
    if (s.role == StateRole::kSlidingVariable && !scalar) s_at_ = offset;
    if (s.role == StateRole::kNussbaumArgument && scalar) zeta_at_ = offset;
    if (s.role == StateRole::kNussbaumGain && scalar) hbar_at_ = offset;
    offset += scalar ? 1 : m;
  }
  Reset();
}

double DivergenceWatch::At(std::span<const double> states, int offset) {
  return offset >= 0 && static_cast<std::size_t>(offset) < states.size()
             ? states[static_cast<std::size_t>(offset)]
             : kUnknown;
}

void DivergenceWatch::Reset() {
  for (Bucket& b : buckets_) b = Bucket{};
  gain_norm_ = kUnknown;
  t_last_ = 0;
  wrong_sign_ = seen_sign_ = false;
  flip_time_ = -1;
  flip_zeta_ = gain_before_flip_ = 0;
}

void DivergenceWatch::OnControl(double t, const Eigen::VectorXd& e, const Eigen::VectorXd& u,
                                const Eigen::VectorXd& u_a, const Eigen::VectorXd& rho,
                                std::span<const double> law_states, double margin,
                                scenes::Plant& plant) {
  const auto index = static_cast<long long>(std::floor(t / bucket_length_));
  Bucket& b = buckets_[static_cast<std::size_t>(index % kBuckets)];
  // ‖s‖ of a law that declares s (and then the loop gain), else ‖e‖ for the evidence only.
  const double s_norm =
      s_at_ >= 0 && static_cast<std::size_t>(s_at_ + m_) <= law_states.size()
          ? Eigen::Map<const Eigen::VectorXd>(law_states.data() + s_at_, m_).norm()
          : kUnknown;
  const double error_norm = s_at_ >= 0 ? s_norm : e.norm();
  const double zeta = At(law_states, zeta_at_), hbar = At(law_states, hbar_at_);
  if (b.index != index) {
    b = Bucket{};
    b.index = index;
    b.t_first = t;
    b.zeta_first = zeta;
    b.s_first = error_norm;
    b.margin_min = margin;
    // ‖g·ρ‖₂ once per bucket: g costs m unit responses on an arm.
    if (plant.InputGain(t, g_) && g_.allFinite() && rho.allFinite()) {
      grho_ = g_;
      for (int j = 0; j < m_; ++j) grho_.col(j) *= rho[j];
      gram_.noalias() = grho_.transpose() * grho_;
      solver_.compute(gram_, Eigen::EigenvaluesOnly);
      gain_norm_ = std::sqrt(std::max(0.0, solver_.eigenvalues()[m_ - 1]));
    } else {
      gain_norm_ = kUnknown;
    }
  }
  ++b.ticks;
  b.t_last = t;
  b.zeta_last = zeta;
  b.hbar_last = hbar;
  b.s_last = error_norm;
  if (!(margin >= b.margin_min)) b.margin_min = margin;  // NaN-safe: NaN never replaces
  if (!(margin > 0) && std::isfinite(margin)) ++b.margin_failing;
  if (setting_.saturation.size() == m_) {
    for (int i = 0; i < m_; ++i) {
      if (std::abs(u_a[i]) >= setting_.saturation[i]) {
        ++b.saturated;
        b.pinned_limit = setting_.saturation[i];
        break;
      }
    }
  }
  // Γ = h·K·‖gρ‖₂ with the law's gain K = ‖u‖/‖s‖ (exact for u ∝ s, as in (fu2) and (ru2)).
  double gain = kUnknown;
  if (s_norm > 0 && std::isfinite(s_norm)) {
    gain = setting_.control_period * (u.norm() / s_norm) * gain_norm_;
  }
  b.gain_last = gain;
  if (gain > b.gain_max) b.gain_max = gain;
  if (std::isfinite(hbar) && hbar != 0) {
    const bool wrong = setting_.polarity * hbar > 0;
    if (wrong && seen_sign_ && !wrong_sign_) {  // rare: once per lobe left
      flip_time_ = t;
      flip_zeta_ = zeta;
      gain_before_flip_ = GainMaxBefore(t);
    }
    wrong_sign_ = wrong;
    seen_sign_ = true;
  }
  t_last_ = t;
}

struct DivergenceWatch::Window {
  double t_from{0}, t_to{0};
  long long ticks{0}, saturated{0}, margin_failing{0};
  double zeta_from{kUnknown}, zeta_to{kUnknown}, s_from{kUnknown}, s_to{kUnknown};
  double gain_max{kUnknown}, margin_min{kUnknown}, pinned_limit{0};
};

double DivergenceWatch::GainMaxBefore(double t) const {
  const auto last = static_cast<long long>(std::floor(t / bucket_length_));
  double gain = 0;
  for (long long index = std::max(0LL, last - kBuckets + 1); index <= last; ++index) {
    const Bucket& b = buckets_[static_cast<std::size_t>(index % kBuckets)];
    if (b.index == index && b.gain_max > gain) gain = b.gain_max;
  }
  return gain;
}

DivergenceWatch::Window DivergenceWatch::Aggregate(double t_end) const {
  Window w;
  const auto last = static_cast<long long>(std::floor(t_end / bucket_length_));
  w.t_to = t_last_;
  w.t_from = t_last_;
  for (long long index = last - kBuckets + 1; index <= last; ++index) {
    if (index < 0) continue;
    const Bucket& b = buckets_[static_cast<std::size_t>(index % kBuckets)];
    if (b.index != index) continue;
    if (w.ticks == 0) {
      w.t_from = b.t_first;
      w.zeta_from = b.zeta_first;
      w.s_from = b.s_first;
    }
    w.ticks += b.ticks;
    w.saturated += b.saturated;
    w.margin_failing += b.margin_failing;
    w.zeta_to = b.zeta_last;
    w.s_to = b.s_last;
    if (!(b.gain_max <= w.gain_max)) w.gain_max = b.gain_max;
    if (!(b.margin_min >= w.margin_min)) w.margin_min = b.margin_min;
    if (b.pinned_limit > 0) w.pinned_limit = b.pinned_limit;
  }
  return w;
}

Diagnosis DivergenceWatch::Explain(double t_end, std::span<const double> last_states) const {
  const DivergenceSetting& x = setting_;
  const Window w = Aggregate(t_end);
  const double span = std::max(w.t_to - w.t_from, x.control_period);
  // ζ and ħ as the law declares them: a law without them prints neither (no "zeta = nan").
  const double last_zeta = At(last_states, zeta_at_), last_hbar = At(last_states, hbar_at_);
  const bool has_zeta = std::isfinite(last_zeta);
  const std::string hbar_text =
      std::isfinite(last_hbar) ? absl::StrFormat(", hbar = %.3g", last_hbar) : "";
  const std::string zeta_text =
      has_zeta ? absl::StrFormat("; at the last control update zeta = %.4g%s", last_zeta,
                                 hbar_text)
               : "";
  const std::string s_text =
      w.ticks == 0
          ? std::string("at the first control update")
          : absl::StrFormat("%s went from %.3g to %.3g over the last %.3g s",
                            s_at_ >= 0 ? "||s||" : "||e||", w.s_from, w.s_to, span);
  const std::string gain_text =
      std::isfinite(w.gain_max) ? absl::StrFormat("; loop gain at most %.3g", w.gain_max) : "";
  const bool hold = x.control_period > x.dt * (1 + 1e-9);
  const std::string period_text =
      hold ? absl::StrFormat("h = %g s (the control period, %d physics steps)", x.control_period,
                             static_cast<int>(std::lround(x.control_period / x.dt)))
           : absl::StrFormat("h = dt = %g s", x.dt);
  const std::string remedy =
      hold ? "the control period is too long for the loop's gain; a smaller dt will not help, a "
             "shorter control period will"
           : "the step is too long for the loop's gain; compare a smaller dt";
  Diagnosis d;

  if (x.known_direction && x.polarity < 0) {
    d.cause = DivergenceCause::kReversedPolarity;
    d.text = absl::StrFormat(
        "%s assumes the control direction b = +1 and the actuators are reversed (b = -1): its "
        "feedback pushes s away (%s): reversed polarity; a smaller dt will not help, a law for an "
        "unknown direction (proposed) will",
        x.controller, s_text);
    return d;
  }
  for (const RhoViolation& v : x.rho_violations) {
    if (v.non_positive && v.first_time <= t_end) {
      d.cause = DivergenceCause::kAssumption;
      d.text = absl::StrFormat(
          "rho%d <= 0 from t = %.6g s (min %.4g, found before the run): actuator %d is lost or "
          "pushes the wrong way, det(alpha*g*rho) changes sign, and no alpha > 0 keeps "
          "alpha*g*rho + rho*g'*alpha definite with the sign it had (Assumption 4 fails); %s%s; "
          "a smaller dt will not help",
          v.actuator + 1, v.first_time, v.worst, v.actuator + 1, s_text, zeta_text);
      return d;
    }
  }
  if (w.margin_failing > 0) {
    d.cause = DivergenceCause::kAssumption;
    d.text = absl::StrFormat(
        "the measured controllability margin was <= 0 (min %.4g) at %.0f%% of the control ticks "
        "of the last %.3g s: Assumption 4 fails for the chosen alpha; %s%s; a smaller dt will "
        "not help",
        w.margin_min, 100.0 * static_cast<double>(w.margin_failing) / static_cast<double>(w.ticks),
        span, s_text, zeta_text);
    return d;
  }
  const double pinned =
      w.ticks > 0 ? static_cast<double>(w.saturated) / static_cast<double>(w.ticks) : 0.0;
  if (x.saturation.size() > 0 && pinned >= kPinnedFraction) {
    d.cause = DivergenceCause::kSaturation;
    const std::string what =
        has_zeta ? absl::StrFormat("zeta grew from %.4g to %.4g%s", w.zeta_from, last_zeta,
                                   std::isfinite(last_hbar)
                                       ? absl::StrFormat(" (hbar = %.3g at the last control "
                                                         "update)",
                                                         last_hbar)
                                       : "")
                 : s_text;
    const std::string limit =
        x.input_unit.empty() ? absl::StrFormat("%g", w.pinned_limit)
                             : absl::StrFormat("%g %s", w.pinned_limit, x.input_unit);
    d.text = absl::StrFormat(
        "%s while u_a was pinned at the %s limit for %.0f%% of the last %.3g s: saturation "
        "wind-up; a smaller dt will not help, a larger limit or a law that knows the limit will",
        what, limit, 100.0 * pinned, span);
    return d;
  }
  // (fu2) stabilises when b·ħ(ζ) < 0 (Assumption 4 with α > 0: the sign of αGρ + ρGᵀα is b's
  // for an arm and for (afs1)). Which came first tells the step from the lobe: a discrete loop
  // past its bound throws ζ out of its lobe; a loop within it leaves the lobe by itself.
  if (has_zeta && std::isfinite(last_hbar) && x.polarity * last_hbar > 0 && flip_time_ >= 0) {
    if (gain_before_flip_ > kLoopGainBound) {
      d.cause = hold ? DivergenceCause::kHold : DivergenceCause::kStep;
      d.smaller_dt_may_help = !hold;
      d.text = absl::StrFormat(
          "the discrete loop gain h*||u||/||s||*||g*rho|| reached %.3g (an explicit step is stable "
          "below %g) with %s, which threw zeta out of its stabilising lobe (zeta = %.4g at t = "
          "%.6g s, where hbar changes sign)%s: %s",
          gain_before_flip_, kLoopGainBound, period_text, flip_zeta_, flip_time_, zeta_text,
          remedy);
      return d;
    }
    d.cause = DivergenceCause::kNussbaumLobe;
    d.text = absl::StrFormat(
        "zeta left its stabilising lobe at t = %.6g s (zeta = %.4g, where hbar changes sign) "
        "with the discrete loop gain at most %.3g (stable below %g), so hbar then had the wrong "
        "sign for b = %+g%s: the Nussbaum search leaves the lobe that stabilised the loop and "
        "the next lobe of the right sign needs a gain |hbar| the loop cannot survive; a "
        "smaller dt will not help",
        flip_time_, flip_zeta_, gain_before_flip_, kLoopGainBound, x.polarity, zeta_text);
    return d;
  }
  if (w.gain_max > kLoopGainBound) {
    d.cause = hold ? DivergenceCause::kHold : DivergenceCause::kStep;
    d.smaller_dt_may_help = !hold;
    d.text = absl::StrFormat(
        "the discrete loop gain h*||u||/||s||*||g*rho|| reached %.3g (an explicit step is stable "
        "below %g) with %s%s: %s",
        w.gain_max, kLoopGainBound, period_text, zeta_text, remedy);
    return d;
  }
  d.text = absl::StrFormat("no known cause recognised (%s%s%s)", s_text, gain_text, zeta_text);
  return d;
}

}  // namespace armbench::sim
