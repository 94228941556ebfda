// One closed-loop step: reference + controller + faults + plant + metrics + recording.
#include <benchmark/benchmark.h>
#include <time.h>

#include "scenarios/presets.h"
#include "scenes/plant_factory.h"
#include "sim/simulation.h"

namespace armbench::sim {
namespace {

void BM_ClosedLoopStep(benchmark::State& state, const char* preset,
                       const char* controller, bool healthy = false,
                       bool controllability = false, int decimation = 1,
                       bool recorded = true, bool expression_reference = false) {
  auto scenario = scenarios::FindPreset(preset);
  if (!scenario.ok()) {
    state.SkipWithError(std::string(scenario.status().message()).c_str());
    return;
  }
  auto tuned = scenarios::TunedController(controller, preset);
  if (!tuned.ok()) {
    state.SkipWithError(std::string(tuned.status().message()).c_str());
    return;
  }
  scenario->controller = *tuned;
  scenario->options.duration = 2.0;
  // Record every step: the worst case of the product. The /decimated variant records at the
  // preset's 1 kHz (decimation 100): envelopes and the divergence tail's ring (a row copy per
  // step) instead of a sample per step.
  scenario->options.decimation = decimation;
  // Healthy: no fault profile, no disturbance — what the muparser expressions cost per step.
  if (healthy) scenario->faults = scenes::FaultScenarioSpec{};
  // The presets measure Assumption 4 with the paper's α; the step's own cost is without it, the
  // /controllability variant prices the measurement (m unit responses + an m×m eigensolve per tick).
  if (!controllability) scenario->options.controllability.alpha = scenarios::AlphaKind::kOff;
  // The same q_d written as expressions of t (a user's own reference): 3m of them per step.
  if (expression_reference) {
    scenes::ReferenceSpec& reference = scenario->reference;
    reference.kind = scenes::ReferenceSpec::Kind::kExpression;
    reference.positions = {"0.5+0.5*sin(t)", "0.5-0.5*cos(t)", "0.5-0.5*sin(t)"};
    reference.velocities = {"0.5*cos(t)", "0.5*sin(t)", "-0.5*cos(t)"};
    reference.accelerations = {"-0.5*sin(t)", "0.5*cos(t)", "0.5*sin(t)"};
  }
  auto sim = Simulation::Create(*scenario);
  if (!sim.ok()) {
    state.SkipWithError(std::string(sim.status().message()).c_str());
    return;
  }
  std::int64_t steps = 0;
  // Storage reserved once and reused: first-touch page faults are the allocator's cost, not the
  // step's (they are expensive on this VM).
  Trajectory trajectory(**sim);
  (*sim)->Run(&trajectory);  // warm-up: touches the storage's pages once
  for (auto _ : state) {
    trajectory.clear();
    // /unrecorded: no sink (what the recording costs is the difference).
    const RunResult r = (*sim)->Run(recorded ? &trajectory : nullptr);
    steps += r.steps;
    benchmark::DoNotOptimize(trajectory.column("q")->data());
  }
  state.SetItemsProcessed(steps);
  // Seconds per physics step (printed with an SI prefix: "1.5u" = 1.5 µs).
  state.counters["per_step"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate |
                                                         benchmark::Counter::kInvert);
}

BENCHMARK_CAPTURE(BM_ClosedLoopStep, paper-arm3, "paper-arm3", "proposed")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, paper-arm3/song_huang, "paper-arm3",
                  "song_huang")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, paper-arm3/healthy, "paper-arm3", "proposed",
                  true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, paper-arm3/controllability, "paper-arm3", "proposed",
                  false, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, paper-arm3/decimated, "paper-arm3", "proposed", false,
                  false, 100)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, paper-arm3/unrecorded, "paper-arm3", "proposed", false,
                  false, 1, false)
    ->Unit(benchmark::kMillisecond);
// The least closed loop the product runs: no fault profile, no disturbance, nothing recorded;
// with the proposed law, then with pd (reference, metrics and the divergence watch around the
// cheapest law). What these cost over BM_PlantStep is the floor of the loop's overhead.
BENCHMARK_CAPTURE(BM_ClosedLoopStep, paper-arm3/healthy/unrecorded, "paper-arm3", "proposed",
                  true, false, 1, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, paper-arm3/pd/healthy/unrecorded, "paper-arm3", "pd", true,
                  false, 1, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, paper-arm3/expression_reference, "paper-arm3", "proposed",
                  false, false, 1, true, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, paper-mimo2, "paper-mimo2", "proposed")
    ->Unit(benchmark::kMillisecond);
// Per joint count on the URDF arms (6 and 7 DOF; 3 DOF is paper-arm3 above).
// The UR5 with proposed_known: the proposed law finds no stable dt there (docs/choices.md).
BENCHMARK_CAPTURE(BM_ClosedLoopStep, ur5-faults, "ur5-faults", "proposed_known")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, panda7-faults, "panda7-faults", "proposed")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, panda7-faults/healthy, "panda7-faults",
                  "proposed", true)
    ->Unit(benchmark::kMillisecond);

// This thread's CPU time [s]: on a shared machine a preempted stretch is not counted.
double ThreadSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The closed loop over the plant's own step, both sides interleaved in each iteration (CPU
// time): BM_StepRatios' closed_over_plant without MuJoCo. The loop as BM_ClosedLoopStep (2 s,
// every step recorded, Assumption 4 off); the plant stepped alone at a constant torque.
// `preset` may be a fault class's preset (paper-arm3-delay, …): what its stages add.
void BM_ClosedOverPlant(benchmark::State& state, const char* preset) {
  auto scenario = scenarios::FindPreset(preset);
  auto tuned = scenarios::TunedController("proposed", "paper-arm3");
  if (!scenario.ok() || !tuned.ok()) {
    state.SkipWithError("no such preset");
    return;
  }
  scenario->controller = *tuned;
  scenario->options.duration = 2.0;
  scenario->options.decimation = 1;
  scenario->options.controllability.alpha = scenarios::AlphaKind::kOff;
  auto sim = Simulation::Create(*scenario);
  auto plant = scenes::CreatePlant(scenario->scene);
  if (!sim.ok() || !plant.ok()) {
    state.SkipWithError("the run did not build");
    return;
  }
  Trajectory trajectory(**sim);
  (*sim)->Run(&trajectory);
  const std::int64_t steps = (*sim)->total_steps();
  const Eigen::VectorXd u = Eigen::VectorXd::Constant((*plant)->dof(), 0.5);
  const double dt = scenario->options.dt;
  double closed_s = 0, plant_s = 0;
  for (auto _ : state) {
    const double t0 = ThreadSeconds();
    trajectory.clear();
    benchmark::DoNotOptimize((*sim)->Run(&trajectory).steps);
    const double t1 = ThreadSeconds();
    (*plant)->Reset(scenario->scene.q0, scenario->scene.dq0);
    for (std::int64_t k = 0; k < steps; ++k) {
      (*plant)->Step(static_cast<double>(k) * dt, dt, u, nullptr);
      benchmark::DoNotOptimize((*plant)->q().data());
    }
    const double t2 = ThreadSeconds();
    closed_s += t1 - t0;
    plant_s += t2 - t1;
  }
  const double n = static_cast<double>(state.iterations()) * static_cast<double>(steps);
  state.counters["plant"] = plant_s / n;  // CPU s per step
  state.counters["closed_loop"] = closed_s / n;
  state.counters["closed_over_plant"] = closed_s / plant_s;
}
BENCHMARK_CAPTURE(BM_ClosedOverPlant, paper-arm3, "paper-arm3")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(BM_ClosedOverPlant, paper-arm3-delay, "paper-arm3-delay")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(BM_ClosedOverPlant, paper-arm3-noise, "paper-arm3-noise")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);

}  // namespace
}  // namespace armbench::sim
