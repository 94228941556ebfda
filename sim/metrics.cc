#include "sim/metrics.h"

#include <algorithm>
#include <cmath>

namespace armbench::sim {

std::vector<std::pair<std::string_view, std::optional<double>>> Metrics::Named() const {
  return {
      {"rms_e", rms_e},
      {"rms_e_pre_fault", rms_e_pre_fault},
      {"rms_e_post_fault", rms_e_post_fault},
      {"max_abs_e_tail", max_abs_e_tail},
      {"iae", iae},
      {"ise", ise},
      {"max_abs_u", max_abs_u},
      {"u_energy", u_energy},
      {"u_tv_rate", u_tv_rate},
      {"post_fault_peak_e", post_fault_peak_e},
      {"settling_time", settling_time},
      {"recovery_time", recovery_time},
      {"max_zeta", max_zeta},
      {"max_theta_hat", max_theta_hat},
      {"final_zeta", final_zeta},
      {"final_theta_hat", final_theta_hat},
  };
}

void Metrics::DropNonFinite() {
  for (std::optional<double>* m :
       {&rms_e, &rms_e_pre_fault, &rms_e_post_fault, &max_abs_e_tail, &iae, &ise, &max_abs_u,
        &u_energy, &u_tv_rate, &post_fault_peak_e, &settling_time, &recovery_time, &max_zeta,
        &max_theta_hat, &final_zeta, &final_theta_hat}) {
    if (m->has_value() && !std::isfinite(**m)) m->reset();
  }
}

MetricsAccumulator::MetricsAccumulator(int m, double dt, double duration, double fault_time,
                                       double band)
    : dt_(dt),
      fault_time_(fault_time),
      band_(band),
      tail_start_(0.75 * duration),
      prev_u_(Eigen::VectorXd::Zero(m)) {}

void MetricsAccumulator::Add(double t, const Eigen::Ref<const Eigen::VectorXd>& e,
                             const Eigen::Ref<const Eigen::VectorXd>& u, bool new_control,
                             double zeta, double theta_hat) {
  const double e2 = e.squaredNorm();
  const double e_norm = std::sqrt(e2);
  ++n_;
  sum_e2_ += e2;
  sum_abs_e_ += e.lpNorm<1>();
  if (t < fault_time_) {
    ++n_pre_;
    sum_e2_pre_ += e2;
  } else {
    ++n_post_;
    sum_e2_post_ += e2;
    post_peak_ = std::max(post_peak_, e_norm);
    if (e_norm >= band_) last_outside_post_ = t;
  }
  if (e_norm >= band_) last_outside_ = t;
  if (t >= tail_start_) {
    has_tail_ = true;
    max_abs_e_tail_ = std::max(max_abs_e_tail_, e.lpNorm<Eigen::Infinity>());
  }
  max_abs_u_ = std::max(max_abs_u_, u.lpNorm<Eigen::Infinity>());
  sum_u2_ += u.squaredNorm();
  if (new_control) {
    if (has_prev_u_) tv_ += (u - prev_u_).lpNorm<1>();
    prev_u_ = u;
    has_prev_u_ = true;
  }
  if (std::isfinite(zeta)) {
    max_zeta_ = has_zeta_ ? std::max(max_zeta_, zeta) : zeta;
    final_zeta_ = zeta;
    has_zeta_ = true;
  }
  if (std::isfinite(theta_hat)) {
    max_theta_ = has_theta_ ? std::max(max_theta_, theta_hat) : theta_hat;
    final_theta_ = theta_hat;
    has_theta_ = true;
  }
}

namespace {
// Time from `origin` after which ‖e‖ stayed under the band: null when the last step seen was
// still outside it (never settled).
std::optional<double> SettledAfter(double last_outside, double last_t, double origin, double dt) {
  if (last_outside < origin) return 0.0;
  if (last_outside >= last_t) return std::nullopt;
  return last_outside + dt - origin;
}
}  // namespace

Metrics MetricsAccumulator::Finish(double end_time) const {
  Metrics r;
  if (n_ == 0) return r;
  const double last_t = static_cast<double>(n_ - 1) * dt_;
  r.rms_e = std::sqrt(sum_e2_ / static_cast<double>(n_));
  if (n_pre_ > 0) r.rms_e_pre_fault = std::sqrt(sum_e2_pre_ / static_cast<double>(n_pre_));
  if (n_post_ > 0) {
    r.rms_e_post_fault = std::sqrt(sum_e2_post_ / static_cast<double>(n_post_));
    r.post_fault_peak_e = post_peak_;
    r.recovery_time = SettledAfter(last_outside_post_, last_t, fault_time_, dt_);
  }
  if (has_tail_) r.max_abs_e_tail = max_abs_e_tail_;
  r.iae = sum_abs_e_ * dt_;
  r.ise = sum_e2_ * dt_;
  r.max_abs_u = max_abs_u_;
  r.u_energy = sum_u2_ * dt_;
  if (end_time > 0) r.u_tv_rate = tv_ / end_time;
  r.settling_time = SettledAfter(last_outside_, last_t, 0.0, dt_);
  if (has_zeta_) {
    r.max_zeta = max_zeta_;
    r.final_zeta = final_zeta_;
  }
  if (has_theta_) {
    r.max_theta_hat = max_theta_;
    r.final_theta_hat = final_theta_;
  }
  return r;
}

}  // namespace armbench::sim
