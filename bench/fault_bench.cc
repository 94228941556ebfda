// The fault model's cost per physics step on paper-arm3 (ρ, ε of t alone and τ_d of the state):
// Apply() + Evaluate() with the loop's step times declared (SetStepTimes: ρ and ε evaluated a
// block of steps ahead) and without (every expression evaluated at every call), side by side.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <string>

#include "scenarios/presets.h"
#include "scenes/fault_model.h"

namespace armbench::scenes {
namespace {

void BM_FaultModelStep(benchmark::State& state, bool ahead) {
  auto preset = scenarios::FindPreset("paper-arm3");
  if (!preset.ok()) {
    state.SkipWithError(std::string(preset.status().message()).c_str());
    return;
  }
  const int m = static_cast<int>(preset->scene.q0.size());
  auto faults = FaultModel::Create(preset->faults, m);
  if (!faults.ok()) {
    state.SkipWithError(std::string(faults.status().message()).c_str());
    return;
  }
  const double dt = preset->options.dt;
  if (ahead) (*faults)->SetStepTimes(dt);
  const Eigen::VectorXd q = preset->scene.q0, dq = Eigen::VectorXd::Constant(m, 0.5);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(m, 10.0);
  Eigen::VectorXd u_a(m), rho(m), tau_d(m);
  // 8 s of steps cycled: both sides of the fault jump at 5 s.
  const std::int64_t steps = static_cast<std::int64_t>(8.0 / dt);
  std::int64_t k = 0;
  for (auto _ : state) {
    const double t = static_cast<double>(k) * dt;
    benchmark::DoNotOptimize((*faults)->Apply(t, q, dq, u, u_a, rho));
    (*faults)->Evaluate(t, q, dq, tau_d);
    benchmark::DoNotOptimize(tau_d.data());
    if (++k == steps) k = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_FaultModelStep, paper-arm3/ahead, true);
BENCHMARK_CAPTURE(BM_FaultModelStep, paper-arm3/per_call, false);

}  // namespace
}  // namespace armbench::scenes
