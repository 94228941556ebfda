// What each fault stage costs per physics step (actuator kinds) or per control tick (sensor
// kinds), on paper-arm3's three joints: the chain of scenes/fault_chains.h with one fault of the
// kind on every joint, stepped as the loop steps it. A run without a chain's faults skips it
// (Simulation::Run), so these are the whole price of using a kind.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "scenes/fault_chains.h"
#include "scenes/fault_kinds.h"

namespace armbench::scenes {
namespace {

constexpr int kM = 3;
constexpr double kDt = 1e-5;

FaultScenarioSpec WithKindOnEveryJoint(const FaultKindRow& row) {
  FaultScenarioSpec spec;
  spec.saturation_limits = {50.0};
  for (int joint = 1; joint <= kM; ++joint) {
    StageFault f{std::string(row.name), joint, SensedSignal::kQ, 0.0, kForever, {}};
    for (const FaultParam& p : row.params) {
      // Values that keep every stage working: a delay of 1 ms (100 steps), a rate that binds.
      double v = p.bound == FaultBound::kSign ? 1.0 : p.bound == FaultBound::kSeed ? joint : 0.5;
      if (row.name == "delay") v = 1e-3;
      if (row.name == "lock") v = std::nan("");
      f.params.push_back(v);
    }
    (row.place == FaultPlace::kActuator ? spec.actuator_faults : spec.sensor_faults).push_back(f);
  }
  return spec;
}

void BM_FaultStage(benchmark::State& state, const char* name) {
  const FaultKindRow* row = FindFaultKind(name, FaultPlace::kActuator);
  if (row == nullptr) row = FindFaultKind(name, FaultPlace::kSensor);
  if (row == nullptr) {
    state.SkipWithError("no such kind");
    return;
  }
  const FaultScenarioSpec spec = WithKindOnEveryJoint(*row);
  const FaultCheckContext context{kM, kDt, 20.0, &spec};
  auto actuators = ActuatorChain::Create(spec, context, base::FieldPath());
  auto sensors = SensorChain::Create(spec, context, kDt, base::FieldPath());
  if (!actuators.ok() || !sensors.ok()) {
    state.SkipWithError("the chain did not build");
    return;
  }
  Eigen::VectorXd u(kM), delayed(kM), q(kM), dq(kM);
  u << 1.0, -2.0, 3.0;
  q << 0.5, 0.1, 0.12;
  dq.setZero();
  const bool actuator = row->place == FaultPlace::kActuator;
  std::int64_t k = 0;
  for (auto _ : state) {
    const double t = static_cast<double>(k++) * kDt;
    u[0] = std::sin(1e-3 * static_cast<double>(k));  // a command that moves
    if (actuator) {
      actuators->Delay(t, u, delayed);
      actuators->Shape(t, delayed);
      benchmark::DoNotOptimize(delayed.data());
    } else {
      q[0] = u[0];
      sensors->Measure(t, q, dq);
      benchmark::DoNotOptimize(sensors->q().data());
    }
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK_CAPTURE(BM_FaultStage, delay, "delay");
BENCHMARK_CAPTURE(BM_FaultStage, dead_zone, "dead_zone");
BENCHMARK_CAPTURE(BM_FaultStage, lag, "lag");
BENCHMARK_CAPTURE(BM_FaultStage, rate_limit, "rate_limit");
BENCHMARK_CAPTURE(BM_FaultStage, lock, "lock");
BENCHMARK_CAPTURE(BM_FaultStage, float, "float");
BENCHMARK_CAPTURE(BM_FaultStage, hard_over, "hard_over");
BENCHMARK_CAPTURE(BM_FaultStage, bias, "bias");
BENCHMARK_CAPTURE(BM_FaultStage, drift, "drift");
BENCHMARK_CAPTURE(BM_FaultStage, noise, "noise");
BENCHMARK_CAPTURE(BM_FaultStage, quantization, "quantization");
BENCHMARK_CAPTURE(BM_FaultStage, frozen, "frozen");
BENCHMARK_CAPTURE(BM_FaultStage, dropout, "dropout");

}  // namespace
}  // namespace armbench::scenes
