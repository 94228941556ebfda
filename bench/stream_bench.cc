// Streaming every sample of a paper-arm3 run over loopback TCP against the same run in the sim
// library alone: samples/s of each and the ratio (goal: streaming adds ≤ 15%).
#include <benchmark/benchmark.h>
#include <grpcpp/grpcpp.h>
#include <malloc.h>

#include <chrono>
#include <ctime>

#include "bench/loopback.h"
#include "scenarios/presets.h"
#include "server/server.h"
#include "sim/simulation.h"
#include "spdlog/spdlog.h"

namespace armbench::server {
namespace {

// The library's samples go nowhere: the run alone, sample callback included.
class CountingSink final : public sim::SampleSink {
 public:
  bool OnSample(const sim::SampleView& x) override {
    benchmark::DoNotOptimize(x.values[1]);  // q
    ++samples;
    return true;
  }
  std::int64_t samples{0};
};

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// 200,000 samples, one per physics step (decimation 1) at the preset's dt: 20 s at dt = 1e-4,
// 2 s at dt = 1e-5 (the presets' step: 1e-4 diverges).
void BM_StreamAllSamples(benchmark::State& state, const char* preset) {
  constexpr std::int64_t kSamples = 200'000;
  auto scenario = scenarios::FindPreset(preset);
  if (!scenario.ok()) {
    state.SkipWithError(std::string(scenario.status().message()).c_str());
    return;
  }
  const double dt = scenario->options.dt;
  scenario->options.decimation = 1;
  scenario->options.duration = static_cast<double>(kSamples) * dt;
  auto simulation = sim::Simulation::Create(*scenario);
  if (!simulation.ok()) {
    state.SkipWithError(std::string(simulation.status().message()).c_str());
    return;
  }
  // As armbench-server's main() does: chunk-sized buffers stay on the heap.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  // The server's per-run log lines would land in the benchmark's output: warnings only.
  spdlog::set_level(spdlog::level::warn);
  auto loopback = bench::StartLoopbackServer(state);
  if (!loopback) return;
  auto& stub = loopback->stub;
  v1::SimulateRequest request;
  request.set_preset(preset);
  request.mutable_options()->set_decimation(1);
  request.mutable_options()->set_duration(scenario->options.duration);

  double alone_s = 0, streamed_s = 0, alone_cpu_s = 0, streamed_cpu_s = 0;
  std::int64_t alone_samples = 0, streamed_samples = 0;
  for (auto _ : state) {
    auto start = std::chrono::steady_clock::now();
    double cpu = bench::ProcessCpuSeconds();
    CountingSink sink;
    (*simulation)->Run(&sink);
    alone_s += Seconds(start);
    alone_cpu_s += bench::ProcessCpuSeconds() - cpu;
    alone_samples += sink.samples;

    start = std::chrono::steady_clock::now();
    cpu = bench::ProcessCpuSeconds();
    grpc::ClientContext context;
    auto reader = stub->Simulate(&context, request);
    v1::SimulateResponse response;
    while (reader->Read(&response)) {
      if (response.has_chunk()) streamed_samples += response.chunk().sample_count();
    }
    const grpc::Status status = reader->Finish();
    const double took = Seconds(start);
    streamed_cpu_s += bench::ProcessCpuSeconds() - cpu;
    streamed_s += took;
    state.SetIterationTime(took);
    if (!status.ok()) {
      state.SkipWithError(status.error_message().c_str());
      break;
    }
  }
  state.SetLabel("dt=" + std::to_string(dt) + " samples=" + std::to_string(kSamples));
  state.counters["streamed_samples_per_s"] = static_cast<double>(streamed_samples) / streamed_s;
  state.counters["alone_samples_per_s"] = static_cast<double>(alone_samples) / alone_s;
  // Streamed time / alone time per sample: 1.15 is the goal's bound.
  state.counters["ratio"] = (streamed_s / static_cast<double>(streamed_samples)) /
                            (alone_s / static_cast<double>(alone_samples));
  // The same for CPU time over all threads: what streaming costs in total, whether or not a
  // spare core hides it from the wall clock (robust to other load on the machine).
  state.counters["cpu_ratio"] = (streamed_cpu_s / static_cast<double>(streamed_samples)) /
                                (alone_cpu_s / static_cast<double>(alone_samples));
}

BENCHMARK_CAPTURE(BM_StreamAllSamples, paper-arm3, "paper-arm3")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);

}  // namespace
}  // namespace armbench::server
