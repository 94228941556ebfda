// Studies' execution costs, each measured as a ratio within one benchmark run (both sides in
// every iteration, so other load on the machine hits both alike):
//   - a summary-only point of a 2 s paper-arm3 run through Sweep over loopback TCP against the
//     same run in the sim library alone (goal: ≤ 5% overhead);
//   - throughput of a sweep on a server with 2 workers against 1 (goal on 2 idle cores: ≥ 1.8×);
//   - 2 replicas with 1 worker each through round_robin against 1 replica (goal: ≥ 1.8×).
// The scaling benchmarks also print, per side, the process's CPU per step (cpu_ns_per_step_*)
// and the cores it kept busy (cores_busy_* = CPU seconds / wall seconds), which split a ratio
// below 2 into its two causes: more CPU per step with 2 (contention: allocator, shared cache
// lines, locks) or cores left idle (the pipeline: too few points in flight to cover each
// point's setup and round trip). Both sides keep 2 calls in flight per worker, the CLI's rule.
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <chrono>
#include <atomic>
#include <ctime>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/connection.h"
#include "client/study_runner.h"
#include "bench/loopback.h"
#include "scenarios/presets.h"
#include "server/server.h"
#include "sim/simulation.h"
#include "spdlog/spdlog.h"

namespace armbench {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

std::unique_ptr<server::Server> StartTcpServer(int workers) {
  spdlog::set_level(spdlog::level::warn);  // no per-call lines in the benchmark's output
  server::ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.workers = workers;
  options.max_queue = 64;
  auto s = server::Server::Start(options);
  return s.ok() ? *std::move(s) : nullptr;
}

std::vector<v1::SweepRun> Runs(const char* preset, int n, double duration) {
  std::vector<v1::SweepRun> runs;
  for (int i = 0; i < n; ++i) {
    v1::SweepRun& run = runs.emplace_back();
    run.set_point(i);
    run.set_variant("proposed");
    run.set_key(absl::StrCat(i));
    run.mutable_request()->set_preset(preset);
    run.mutable_request()->set_summary_only(true);
    run.mutable_request()->mutable_options()->set_duration(duration);
  }
  return runs;
}

// One side of a scaling ratio, summed over the iterations.
struct Throughput {
  std::int64_t steps{0};
  double wall_s{0};
  double cpu_s{0};  // the whole process's: simulation, server, transport and client

  void Report(benchmark::State& state, const std::string& side) const {
    state.counters["steps_per_s_" + side] = static_cast<double>(steps) / wall_s;
    state.counters["cpu_ns_per_step_" + side] = 1e9 * cpu_s / static_cast<double>(steps);
    state.counters["cores_busy_" + side] = cpu_s / wall_s;
  }
  double StepsPerSecond() const { return static_cast<double>(steps) / wall_s; }
};

// A sweep over `connection`, its steps, wall and CPU time added to `side`; false on an error.
bool SweepSteps(client::Connection& connection, const std::vector<v1::SweepRun>& runs,
                int concurrency, Throughput* side) {
  client::SweepOptions options;
  options.concurrency = concurrency;
  std::int64_t total = 0;
  const double cpu_start = bench::ProcessCpuSeconds();
  const auto start = std::chrono::steady_clock::now();
  const absl::Status status =
      client::RunSweep(connection.stub(), runs, options, [&](const v1::SweepResponse& r) {
        total += r.summary().steps();
        return absl::OkStatus();
      });
  side->wall_s += Seconds(start);
  side->cpu_s += bench::ProcessCpuSeconds() - cpu_start;
  side->steps += total;
  return status.ok();
}

void BM_SweepPointOverhead(benchmark::State& state) {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  auto scenario = scenarios::FindPreset("paper-arm3");
  scenario->options.duration = 2.0;  // 200,000 steps at the preset's dt = 1e-5
  auto server = StartTcpServer(1);
  auto connection = client::Connection::Open(absl::StrCat("127.0.0.1:", server->port()));
  if (!connection.ok()) {
    state.SkipWithError(std::string(connection.status().message()).c_str());
    return;
  }
  const std::vector<v1::SweepRun> runs = Runs("paper-arm3", 1, 2.0);
  double alone_s = 0, alone_cpu = 0;
  Throughput swept;
  for (auto _ : state) {
    auto start = std::chrono::steady_clock::now();
    const double cpu = bench::ProcessCpuSeconds();
    auto simulation = sim::Simulation::Create(*scenario);  // the point's setup counts, too
    const sim::RunResult result = (*simulation)->Run(nullptr);
    benchmark::DoNotOptimize(result.steps);
    alone_s += Seconds(start);
    alone_cpu += bench::ProcessCpuSeconds() - cpu;

    const double before = swept.wall_s;
    if (!SweepSteps(**connection, runs, 1, &swept)) {
      state.SkipWithError("sweep failed");
      return;
    }
    state.SetIterationTime(swept.wall_s - before);
  }
  state.counters["ratio"] = swept.wall_s / alone_s;
  state.counters["cpu_ratio"] = swept.cpu_s / alone_cpu;
}
BENCHMARK(BM_SweepPointOverhead)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);

// 8 runs of 0.5 s paper-mimo2 (50,000 steps each) in one study, 2 calls in flight per worker.
void BM_SweepTwoWorkersAgainstOne(benchmark::State& state) {
  auto one = StartTcpServer(1), two = StartTcpServer(2);
  auto c1 = client::Connection::Open(absl::StrCat("127.0.0.1:", one->port()));
  auto c2 = client::Connection::Open(absl::StrCat("127.0.0.1:", two->port()));
  const std::vector<v1::SweepRun> runs = Runs("paper-mimo2", 8, 0.5);
  Throughput w1, w2;
  for (auto _ : state) {
    if (!SweepSteps(**c1, runs, 2, &w1) || !SweepSteps(**c2, runs, 4, &w2)) {
      state.SkipWithError("sweep failed");
      return;
    }
  }
  w1.Report(state, "1_worker");
  w2.Report(state, "2_workers");
  state.counters["ratio"] = w2.StepsPerSecond() / w1.StepsPerSecond();
}
BENCHMARK(BM_SweepTwoWorkersAgainstOne)->Unit(benchmark::kMillisecond)->Iterations(3);

// The diagnostic for the worker ratio: the sim library alone, 1 thread against 2 threads each
// running its own simulation, no server at all. When this ratio is as low as the server's, the
// shortfall is the machine's (cores shared with other load, a shared cache, memory bandwidth),
// not the server's queue, allocator or logging.
void BM_LibraryTwoThreadsAgainstOne(benchmark::State& state) {
  auto scenario = scenarios::FindPreset("paper-mimo2");
  scenario->options.duration = 0.5;
  const auto run_all = [&](int threads, int runs_each) {
    std::vector<std::thread> pool;
    std::atomic<std::int64_t> steps{0};
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back([&] {
        for (int i = 0; i < runs_each; ++i) {
          auto simulation = sim::Simulation::Create(*scenario);
          steps += (*simulation)->Run(nullptr).steps;
        }
      });
    }
    for (auto& t : pool) t.join();
    return steps.load();
  };
  Throughput t1, t2;
  const auto measure = [&](Throughput& side, int threads, int runs_each) {
    const double cpu = bench::ProcessCpuSeconds();
    const auto start = std::chrono::steady_clock::now();
    side.steps += run_all(threads, runs_each);
    side.wall_s += Seconds(start);
    side.cpu_s += bench::ProcessCpuSeconds() - cpu;
  };
  for (auto _ : state) {
    measure(t1, 1, 8);
    measure(t2, 2, 4);
  }
  t1.Report(state, "1_thread");
  t2.Report(state, "2_threads");
  state.counters["ratio"] = t2.StepsPerSecond() / t1.StepsPerSecond();
}
BENCHMARK(BM_LibraryTwoThreadsAgainstOne)->Unit(benchmark::kMillisecond)->Iterations(3);

// The same study on 1 replica with 1 worker, and over 2 such replicas through round_robin.
void BM_SweepTwoReplicasAgainstOne(benchmark::State& state) {
  auto a = StartTcpServer(1), b = StartTcpServer(1);
  auto single = client::Connection::Open(absl::StrCat("127.0.0.1:", a->port()));
  auto pair = client::Connection::Open(
      absl::StrCat("127.0.0.1:", a->port(), ",127.0.0.1:", b->port()));
  const std::vector<v1::SweepRun> runs = Runs("paper-mimo2", 8, 0.5);
  Throughput r1, r2;
  for (auto _ : state) {
    if (!SweepSteps(**single, runs, 2, &r1) || !SweepSteps(**pair, runs, 4, &r2)) {
      state.SkipWithError("sweep failed");
      return;
    }
  }
  r1.Report(state, "1_replica");
  r2.Report(state, "2_replicas");
  state.counters["ratio"] = r2.StepsPerSecond() / r1.StepsPerSecond();
}
BENCHMARK(BM_SweepTwoReplicasAgainstOne)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace armbench
