#include "scenes/fault_chains.h"

#include <cmath>
#include <cstdint>
#include <numbers>

namespace armbench::scenes {
namespace fault_chains_internal {

StageWindow WindowOf(const StageFault& f) { return {f.joint - 1, f.t_start, f.t_end}; }

double LimitOf(const FaultScenarioSpec& spec, int index) {
  const std::vector<double>& limits = spec.saturation_limits;
  return limits.size() == 1 ? limits[0] : limits[static_cast<std::size_t>(index)];
}

template <class Stages>
void ResetAll(Stages& stages) {
  for (auto& stage : stages) stage.Reset();
}

template <class Stages, class Values>
void StepAll(Stages& stages, double t, Values& values) {
  for (auto& stage : stages) {
    const int i = stage.window().index;
    values[i] = stage.Step(t, values[i]);
  }
}

}  // namespace fault_chains_internal

absl::StatusOr<ActuatorChain> ActuatorChain::Create(const FaultScenarioSpec& spec,
                                                    const FaultCheckContext& context,
                                                    const base::FieldPath& path) {
  using namespace fault_chains_internal;
  ActuatorChain chain;
  for (std::size_t i = 0; i < spec.actuator_faults.size(); ++i) {
    const StageFault& f = spec.actuator_faults[i];
    if (absl::Status s = CheckStageFault(f, FaultPlace::kActuator, context,
                                         path.Field("actuator_faults").Index(i));
        !s.ok()) {
      return s;
    }
  }
  // In the table's order (the chain's), each kind's faults in the order given.
  for (const FaultKindRow& row : FaultKinds()) {
    for (const StageFault& f : spec.actuator_faults) {
      if (f.kind != row.name) continue;
      const StageWindow w = WindowOf(f);
      const std::string_view kind = row.name;
      if (kind == "delay") {
        chain.delays_.emplace_back(w, static_cast<int>(std::llround(f.params[0] / context.dt)));
      } else if (kind == "dead_zone") {
        chain.dead_zones_.emplace_back(w, f.params[0]);
      } else if (kind == "lag") {
        chain.lags_.emplace_back(w, f.params[0], context.dt);
      } else if (kind == "rate_limit") {
        chain.rate_limits_.emplace_back(w, f.params[0], context.dt);
      } else if (kind == "lock") {
        chain.locks_.emplace_back(w, f.params[0]);
      } else if (kind == "float") {
        chain.floats_.emplace_back(w);
      } else if (kind == "hard_over") {
        chain.hard_overs_.emplace_back(w, f.params[0] * LimitOf(spec, w.index));
      } else {
        return absl::InternalError(
            absl::StrCat("fault kind ", base::ToAbsl(kind), " has no actuator stage"));
      }
      chain.empty_ = false;
    }
  }
  return chain;
}

void ActuatorChain::Reset() {
  using fault_chains_internal::ResetAll;
  ResetAll(delays_);
  ResetAll(dead_zones_);
  ResetAll(lags_);
  ResetAll(rate_limits_);
  ResetAll(locks_);
  ResetAll(floats_);
  ResetAll(hard_overs_);
}

void ActuatorChain::Delay(double t, const Eigen::VectorXd& u, Eigen::VectorXd& delayed) {
  delayed = u;
  fault_chains_internal::StepAll(delays_, t, delayed);
}

void ActuatorChain::Shape(double t, Eigen::Ref<Eigen::VectorXd> u_a) {
  using fault_chains_internal::StepAll;
  StepAll(dead_zones_, t, u_a);
  StepAll(lags_, t, u_a);
  StepAll(rate_limits_, t, u_a);
  StepAll(locks_, t, u_a);
  StepAll(floats_, t, u_a);
  StepAll(hard_overs_, t, u_a);
}

absl::StatusOr<SensorChain> SensorChain::Create(const FaultScenarioSpec& spec,
                                                const FaultCheckContext& context,
                                                double control_period,
                                                const base::FieldPath& path) {
  using namespace fault_chains_internal;
  SensorChain chain;
  chain.q_.setZero(context.m);
  chain.dq_.setZero(context.m);
  for (std::size_t i = 0; i < spec.sensor_faults.size(); ++i) {
    const StageFault& f = spec.sensor_faults[i];
    if (absl::Status s = CheckStageFault(f, FaultPlace::kSensor, context,
                                         path.Field("sensor_faults").Index(i));
        !s.ok()) {
      return s;
    }
  }
  for (const FaultKindRow& row : FaultKinds()) {
    for (const StageFault& f : spec.sensor_faults) {
      if (f.kind != row.name) continue;
      const StageWindow w = WindowOf(f);
      const int s = f.signal == SensedSignal::kQ ? 0 : 1;
      const std::string_view kind = row.name;
      if (kind == "bias") {
        chain.biases_[s].emplace_back(w, f.params[0]);
      } else if (kind == "drift") {
        chain.drifts_[s].emplace_back(w, f.params[0]);
      } else if (kind == "noise") {
        chain.noises_[s].emplace_back(w, f.params[0], static_cast<std::uint64_t>(f.params[1]));
      } else if (kind == "quantization") {
        // An encoder's count is 2π/counts of q; differenced over a control period, of q̇.
        const double quantum = 2.0 * std::numbers::pi / f.params[0];
        chain.quantizations_[s].emplace_back(w, s == 0 ? quantum : quantum / control_period);
      } else if (kind == "frozen") {
        chain.frozens_[s].emplace_back(w);
      } else if (kind == "dropout") {
        chain.dropouts_[s].emplace_back(w, f.params[0], static_cast<std::uint64_t>(f.params[1]));
      } else {
        return absl::InternalError(
            absl::StrCat("fault kind ", base::ToAbsl(kind), " has no sensor stage"));
      }
      chain.empty_ = false;
    }
  }
  return chain;
}

void SensorChain::Reset() {
  using fault_chains_internal::ResetAll;
  for (int s = 0; s < 2; ++s) {
    ResetAll(biases_[s]);
    ResetAll(drifts_[s]);
    ResetAll(noises_[s]);
    ResetAll(quantizations_[s]);
    ResetAll(frozens_[s]);
    ResetAll(dropouts_[s]);
  }
}

void SensorChain::Measure(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
  using fault_chains_internal::StepAll;
  q_ = q;
  dq_ = dq;
  for (int s = 0; s < 2; ++s) {
    Eigen::VectorXd& y = s == 0 ? q_ : dq_;
    StepAll(biases_[s], t, y);
    StepAll(drifts_[s], t, y);
    StepAll(noises_[s], t, y);
    StepAll(quantizations_[s], t, y);
    StepAll(frozens_[s], t, y);
    StepAll(dropouts_[s], t, y);
  }
}

}  // namespace armbench::scenes
