#include "sim/metrics.h"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "absl/strings/str_cat.h"
#include "controllers/registry.h"
#include "sim/signals.h"

namespace armbench::sim {

std::vector<std::pair<std::string_view, std::optional<double>>> Metrics::Named() const& {
  std::vector<std::pair<std::string_view, std::optional<double>>> named;
  named.reserve(std::size(kMetricTable) + states.size());
  for (const MetricSpec& spec : kMetricTable) named.emplace_back(spec.name, this->*spec.value);
  for (const auto& [name, value] : states) named.emplace_back(name, value);
  return named;
}

std::optional<double> Metrics::Find(std::string_view name) const {
  for (const auto& [n, value] : Named()) {
    if (n == name) return value;
  }
  return std::nullopt;
}

namespace {

// Calls f(name, offset) for every adaptive component of `states` (per-joint states by 1-based
// component: theta1, theta2, …), in the order of Metrics::states.
template <class F>
void ForEachAdaptive(int m, std::span<const controllers::StateInfo> states, F f) {
  int offset = 0;
  for (const controllers::StateInfo& s : states) {
    const int width = s.width == controllers::Width::kScalar ? 1 : m;
    if (s.kind == controllers::StateKind::kAdaptive) {
      for (int i = 0; i < width; ++i) {
        f(s, s.width == controllers::Width::kScalar ? std::string(s.name)
                                                    : absl::StrCat(std::string(s.name), i + 1),
          offset + i);
      }
    }
    offset += width;
  }
}

}  // namespace

bool IsControllabilityMetric(std::string_view name) {
  return name.starts_with("controllability_") || name.starts_with("alpha_");
}

std::vector<MetricInfo> RunMetrics(int m, const scenes::PlantUnits& units,
                                   std::span<const controllers::StateInfo> states,
                                   bool controllability) {
  std::vector<MetricInfo> out;
  for (const MetricSpec& spec : kMetricTable) {
    if (!controllability && IsControllabilityMetric(spec.name)) continue;
    out.push_back({std::string(spec.name), FormatUnit(spec.unit, units), spec.lower_is_better,
                   std::string(spec.definition)});
  }
  for (const StateMetricSpec& spec : kStateMetricTable) {
    ForEachAdaptive(m, states, [&](const controllers::StateInfo& s, const std::string& name, int) {
      out.push_back({absl::StrCat(std::string(spec.prefix), name), FormatUnit(s.unit, units),
                     false,
                     absl::StrCat(std::string(spec.definition), " ", name, ": ",
                                  std::string(s.doc))});
    });
  }
  return out;
}

std::vector<std::string> KnownMetricNames() {
  std::vector<std::string> names;
  const auto add = [&](std::string name) {
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  };
  for (const MetricSpec& spec : kMetricTable) add(std::string(spec.name));
  for (const StateMetricSpec& spec : kStateMetricTable) {
    for (const controllers::ControllerRow& row : controllers::Controllers()) {
      for (const controllers::StateInfo& s : row.states) {
        if (s.kind != controllers::StateKind::kAdaptive) continue;
        add(absl::StrCat(std::string(spec.prefix), std::string(s.name),
                         s.width == controllers::Width::kScalar ? "" : "<i>"));
      }
    }
  }
  return names;
}

bool IsKnownMetricName(std::string_view name) {
  for (const std::string& known : KnownMetricNames()) {
    if (known == name) return true;
    // A per-joint state's component: "max_w<i>" stands for max_w1, max_w2, …
    if (known.ends_with("<i>")) {
      const std::string_view stem = std::string_view(known).substr(0, known.size() - 3);
      if (!name.starts_with(stem) || name.size() == stem.size()) continue;
      const std::string_view index = name.substr(stem.size());
      if (index.front() != '0' &&
          std::all_of(index.begin(), index.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        return true;
      }
    }
  }
  return false;
}

MetricsAccumulator::MetricsAccumulator(int m, double dt, double duration, double fault_time,
                                       double band,
                                       std::span<const controllers::StateInfo> states,
                                       const Eigen::VectorXd& saturation_limits)
    : dt_(dt),
      fault_time_(fault_time),
      band_(band),
      tail_start_(0.75 * duration),
      prev_u_(Eigen::VectorXd::Zero(m)),
      prev_ua_(Eigen::VectorXd::Zero(m)),
      saturation_(saturation_limits) {
  ForEachAdaptive(m, states, [&](const controllers::StateInfo&, const std::string& name,
                                 int offset) { adaptive_.push_back({offset, name}); });
}

void MetricsAccumulator::Add(double t, const Eigen::Ref<const Eigen::VectorXd>& e,
                             const Eigen::Ref<const Eigen::VectorXd>& u,
                             const Eigen::Ref<const Eigen::VectorXd>& u_a, bool new_control,
                             std::span<const double> states) {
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
  max_abs_ua_ = std::max(max_abs_ua_, u_a.lpNorm<Eigen::Infinity>());
  sum_ua2_ += u_a.squaredNorm();
  if (n_ > 1) tv_ua_ += (u_a - prev_ua_).lpNorm<1>();  // n_ counts this step already
  prev_ua_ = u_a;
  // u_a is clamped to exactly ±limit_i, so "at the limit" is an equality.
  if (saturation_.size() != 0 && (u_a.cwiseAbs().array() >= saturation_.array()).any()) {
    ++n_saturated_;
  }
  if (new_control) {
    if (has_prev_u_) tv_ += (u - prev_u_).lpNorm<1>();
    prev_u_ = u;
    has_prev_u_ = true;
    // The states change at control updates only.
    for (Adaptive& a : adaptive_) {
      const double x = states[static_cast<std::size_t>(a.offset)];
      if (!std::isfinite(x)) continue;
      a.max = a.seen ? std::max(a.max, x) : x;
      a.last = x;
      a.seen = true;
    }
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
  r.max_abs_ua = max_abs_ua_;
  r.ua_energy = sum_ua2_ * dt_;
  if (end_time > 0) r.ua_tv_rate = tv_ua_ / end_time;
  if (saturation_.size() != 0) {
    r.saturated_fraction = static_cast<double>(n_saturated_) / static_cast<double>(n_);
  }
  r.settling_time = SettledAfter(last_outside_, last_t, 0.0, dt_);
  // The order of RunMetrics(): the table's rows, each over every adaptive component.
  for (const StateMetricSpec& spec : kStateMetricTable) {
    for (const Adaptive& a : adaptive_) {
      std::optional<double> value;
      if (a.seen) value = spec.reduction == StateMetricSpec::Reduction::kMax ? a.max : a.last;
      r.states.emplace_back(absl::StrCat(std::string(spec.prefix), a.name), value);
    }
  }
  return r;
}

}  // namespace armbench::sim
