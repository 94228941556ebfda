#pragma once
// The actuator chain and the sensor chain of the loop, built from a FaultScenarioSpec's stage
// faults (scenes/fault_kinds.h). Each holds its stages by kind, in the table's order, and a run
// with none of a chain's faults skips it (empty()): it pays only for the stages it uses.
//
//   actuator i:  u_i (the law's, held) → delay → sat(b·ρ_i·ũ_i + ε_i) (the paper's stage,
//                FaultModel) → dead zone → lag → rate limit → lock / float / hard-over → u_a,i
//   sensor:      x (the true q_i or q̇_i) → bias → drift → noise → quantization → frozen →
//                dropout → the measured value the law reads (q_meas, dq_meas)
//
// The stages after the saturation never leave its limits (dead zone shrinks, lag and rate limit
// move between values inside them, a lock value is checked against them, hard-over is the limit).

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "base/field_path.h"
#include "scenes/actuator_stages.h"
#include "scenes/fault_kinds.h"
#include "scenes/sensor_stages.h"
#include "scenes/specs.h"

namespace armbench::scenes {

class ActuatorChain {
 public:
  /// Checks spec.actuator_faults (CheckStageFault; errors name `path`.actuator_faults[i]).
  static absl::StatusOr<ActuatorChain> Create(const FaultScenarioSpec& spec,
                                              const FaultCheckContext& context,
                                              const base::FieldPath& path);
  bool empty() const { return empty_; }
  bool has_delay() const { return !delays_.empty(); }
  void Reset();
  /// The command the paper's stage gets at step time t: u with the delayed actuators' values
  /// u(t − τ). Once per physics step, in time order. Allocation-free.
  void Delay(double t, const Eigen::VectorXd& u, Eigen::VectorXd& delayed);
  /// The stages after the paper's: u_a in place. Once per physics step, in time order.
  void Shape(double t, Eigen::Ref<Eigen::VectorXd> u_a);

 private:
  bool empty_{true};
  std::vector<DelayStage> delays_;
  std::vector<DeadZoneStage> dead_zones_;
  std::vector<LagStage> lags_;
  std::vector<RateLimitStage> rate_limits_;
  std::vector<LockStage> locks_;
  std::vector<FloatStage> floats_;
  std::vector<HardOverStage> hard_overs_;
};

class SensorChain {
 public:
  /// Checks spec.sensor_faults (errors name `path`.sensor_faults[i]); m joints, sensors read at
  /// every `control_period` [s].
  static absl::StatusOr<SensorChain> Create(const FaultScenarioSpec& spec,
                                            const FaultCheckContext& context,
                                            double control_period, const base::FieldPath& path);
  bool empty() const { return empty_; }
  void Reset();
  /// At a control tick t: the measured state from the true one. Allocation-free.
  void Measure(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq);
  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& dq() const { return dq_; }

 private:
  // One kind's stages on q (stages[0]) and on q̇ (stages[1]).
  template <class Stage>
  using PerSignal = std::vector<Stage>[2];
  bool empty_{true};
  Eigen::VectorXd q_, dq_;
  PerSignal<BiasStage> biases_;
  PerSignal<DriftStage> drifts_;
  PerSignal<NoiseStage> noises_;
  PerSignal<QuantizationStage> quantizations_;
  PerSignal<FrozenStage> frozens_;
  PerSignal<DropoutStage> dropouts_;
};

}  // namespace armbench::scenes
