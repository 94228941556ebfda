// The Control RPC's lockstep rate over loopback TCP: a C++ client answering every observation
// of a paper-arm3 run with a PD law (goal: >= 20,000 ticks/s); and the batched lockstep, the
// law computing u every `hold` ticks and saying so (ControlAction.hold_ticks), so only those
// ticks make a round trip. Ticks counts every tick applied. The server runs in a process of its
// own, as remote clients meet it; `in_process` runs it in the benchmark's process, where
// gRPC's pollers of client and server share one epoll set and hand events to each other. The
// Python figures come from bench/control_rate.py against a server.
#include <benchmark/benchmark.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <optional>
#include <ctime>
#include <string>

#include "bench/loopback.h"
#include "server/server.h"
#include "spdlog/spdlog.h"

namespace armbench::server {
namespace {

// 20,000 control ticks: 0.2 s of paper-arm3 at its dt = 1e-5, control every step.
void BM_ControlLockstep(benchmark::State& state, bool summary_only, int hold, bool in_process) {
  constexpr int kTicks = 20'000;
  spdlog::set_level(spdlog::level::warn);
  std::optional<bench::LoopbackServer> loopback;
  std::unique_ptr<bench::ServerProcess> process;
  std::unique_ptr<v1::ArmBench::Stub> stub;
  if (in_process) {
    loopback = bench::StartLoopbackServer(state);
    if (!loopback) return;
    stub = std::move(loopback->stub);
  } else {
    process = bench::ServerProcess::Start(state, 1);
    if (!process) return;
    stub = process->Stub();
  }
  v1::ControlRequest first;
  v1::ControlStart& start = *first.mutable_start();
  start.set_preset("paper-arm3");
  start.mutable_options()->set_duration(kTicks * 1e-5);
  start.set_summary_only(summary_only);
  start.set_label("bench_pd");

  std::int64_t ticks = 0;
  double seconds = 0;
  const double cpu_start = bench::ProcessCpuSeconds();
  v1::ControlResponse response;
  v1::ControlRequest answer;
  auto* u = answer.mutable_action()->mutable_u();
  for (auto _ : state) {
    const auto begin = std::chrono::steady_clock::now();
    grpc::ClientContext context;
    auto stream = stub->Control(&context);
    stream->Write(first);
    while (stream->Read(&response)) {
      if (!response.has_observation()) continue;
      const v1::Observation& x = response.observation();
      u->Resize(x.q_size(), 0.0);
      for (int i = 0; i < x.q_size(); ++i) {
        u->Set(i, -400.0 * (x.q(i) - x.q_ref(i)) - 40.0 * (x.dq(i) - x.dq_ref(i)));
      }
      answer.mutable_action()->set_tick(x.tick());
      answer.mutable_action()->set_hold_ticks(static_cast<std::uint32_t>(hold - 1));
      stream->Write(answer);
      ticks += hold;
    }
    stream->WritesDone();
    const grpc::Status status = stream->Finish();
    const double took =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    seconds += took;
    state.SetIterationTime(took);
    if (!status.ok()) {
      state.SkipWithError(status.error_message().c_str());
      break;
    }
  }
  state.counters["ticks_per_s"] = static_cast<double>(ticks) / seconds;
  // CPU per tick of this process (client, and the server in_process): robust to other load on
  // the machine (the wall-clock rate of a lockstep loop is at the mercy of the scheduler when
  // the cores are shared).
  state.counters[in_process ? "cpu_us_per_tick" : "client_cpu_us_per_tick"] =
      1e6 * (bench::ProcessCpuSeconds() - cpu_start) / static_cast<double>(ticks);
  state.SetLabel("paper-arm3, " + std::to_string(kTicks) + " ticks, " +
                 (summary_only ? "summary only" : "every sample streamed") +
                 (hold > 1 ? ", u held " + std::to_string(hold) + " ticks" : "") +
                 (in_process ? ", server in this process" : ""));
}

BENCHMARK_CAPTURE(BM_ControlLockstep, summary_only, true, 1, false)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_ControlLockstep, with_samples, false, 1, false)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_ControlLockstep, batched_hold_10, true, 10, false)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_ControlLockstep, summary_only_in_process, true, 1, true)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
}  // namespace armbench::server
