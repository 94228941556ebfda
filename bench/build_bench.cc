// What building a run costs before its first step (Simulation::Create: the Bullet world, the
// expressions, the pre-run check of ρ against the PLOE model), for a 20 s paper-arm3 run at
// dt = 1e-5 (2,000,000 control ticks) with the paper's time-varying faults and with constant
// ones (the pre-run check's memo warm, cold, or warm with another fault time per build); and the
// pre-run check alone against checking every control tick (what it used to do), in every
// iteration.
#include <benchmark/benchmark.h>

#include <chrono>
#include <string>

#include <Eigen/Core>

#include "scenarios/presets.h"
#include "scenes/fault_model.h"
#include "sim/controllability.h"
#include "sim/simulation.h"

namespace armbench::sim {
namespace {

scenarios::Scenario Arm3(bool constant_faults) {
  scenarios::Scenario s = *scenarios::FindPreset("paper-arm3");
  if (constant_faults) {
    // The paper's jump at 5 s, with constant effectiveness: ρ = 1, then 0.8 / 0.2 / 0.2.
    for (std::size_t i = 0; i < s.faults.actuators.size(); ++i) {
      auto& segments = s.faults.actuators[i].segments;
      // Assigned as std::string: GCC 12's -Wrestrict misfires on operator=(const char*) here.
      segments[0].rho = std::string("1");
      segments[1].rho = std::string(i == 0 ? "0.8" : "0.2");
    }
  }
  return s;
}

// kWarm: the pre-run check's memo (sim/controllability.h) as a study's later points find it:
// filled by the first iteration. kCold: emptied before every build (a first point, or a study
// of new profiles). kNewFaultTime: warm, with another fault time at every build (a Monte Carlo
// study of fault times, as studies/mimo2-fault-times.yaml): the partial blocks are new.
enum class Memo { kWarm, kCold, kNewFaultTime };

void BM_BuildRun(benchmark::State& state, bool constant_faults, Memo memo) {
  scenarios::Scenario scenario = Arm3(constant_faults);
  ClearRhoCheckMemo();
  double jump = 5.0;
  for (auto _ : state) {
    if (memo == Memo::kCold) ClearRhoCheckMemo();
    if (memo == Memo::kNewFaultTime) {
      jump += 0.0123456;  // not a multiple of dt: the pieces end inside a block
      for (auto& actuator : scenario.faults.actuators) {
        actuator.segments[0].t_end = jump;
        actuator.segments[1].t_start = jump;
      }
    }
    auto sim = Simulation::Create(scenario);
    if (!sim.ok()) {
      state.SkipWithError(std::string(sim.status().message()).c_str());
      return;
    }
    benchmark::DoNotOptimize(sim->get());
  }
}
BENCHMARK_CAPTURE(BM_BuildRun, paper-arm3/expression_faults, false, Memo::kWarm)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BuildRun, paper-arm3/expression_faults/cold, false, Memo::kCold)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BuildRun, paper-arm3/expression_faults/new_fault_time, false,
                  Memo::kNewFaultTime)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BuildRun, paper-arm3/constant_faults, true, Memo::kWarm)
    ->Unit(benchmark::kMillisecond);

// The check as it was: ρ_i(k·h) at every control tick.
std::int64_t EveryTick(scenes::FaultModel& faults, int m, double h, std::int64_t ticks) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd rho(m);
  std::int64_t outside = 0;
  for (std::int64_t k = 0; k < ticks; ++k) {
    faults.Rho(static_cast<double>(k) * h, zero, zero, rho);
    for (int i = 0; i < m; ++i) outside += (rho[i] <= 0 || rho[i] > 1) ? 1 : 0;
  }
  return outside;
}

// Counters: milliseconds per check, piece by piece (CheckRhoProfiles: with its memo empty, and
// again with the memo filled) and tick by tick.
void BM_PreRunRhoCheck(benchmark::State& state, bool constant_faults) {
  const scenarios::Scenario scenario = Arm3(constant_faults);
  const double h = scenario.options.dt;
  const auto ticks = static_cast<std::int64_t>(scenario.options.duration / h);
  auto faults = scenes::FaultModel::Create(scenario.faults, 3);
  if (!faults.ok()) {
    state.SkipWithError(std::string(faults.status().message()).c_str());
    return;
  }
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3);
  double pieces_s = 0, memo_s = 0, every_tick_s = 0;
  for (auto _ : state) {
    ClearRhoCheckMemo();
    auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(CheckRhoProfiles(**faults, 3, h, ticks, zero, zero)->size());
    auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(CheckRhoProfiles(**faults, 3, h, ticks, zero, zero)->size());
    auto t2 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(EveryTick(**faults, 3, h, ticks));
    auto t3 = std::chrono::steady_clock::now();
    pieces_s += std::chrono::duration<double>(t1 - t0).count();
    memo_s += std::chrono::duration<double>(t2 - t1).count();
    every_tick_s += std::chrono::duration<double>(t3 - t2).count();
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["pieces_ms"] = 1e3 * pieces_s / n;  // memo empty: every tick evaluated (bulk)
  state.counters["memo_ms"] = 1e3 * memo_s / n;      // again, with the memo the first one filled
  state.counters["every_tick_ms"] = 1e3 * every_tick_s / n;
}
BENCHMARK_CAPTURE(BM_PreRunRhoCheck, paper-arm3/expression_faults, false)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_PreRunRhoCheck, paper-arm3/constant_faults, true)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
}  // namespace armbench::sim
