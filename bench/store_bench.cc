// The results store's costs:
//   BM_StoreEndedRun   what a run's end costs its worker with --store: the record built (the
//                      header with its resolved scenario, the summary with every metric) and
//                      handed to the writer thread; the commit happens on the writer, while the
//                      run's worker is parked (bound: <= 1 ms).
//   BM_StoreCommitted  the same run until the writer has committed it (what a run's end waits,
//                      parked, before its summary goes out).
//   BM_ListRunsPage    a filtered ListRuns page (controller and a tag, 100 runs) out of 10,000
//                      stored runs (bound: <= 50 ms).
// Runs are paper-arm3's header and a completed run's summary; the store is a file in /tmp.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <future>

#include "absl/strings/str_cat.h"
#include "scenarios/presets.h"
#include "server/run_header.h"
#include "config/translate.h"
#include "sim/simulation.h"
#include "store/provenance.h"
#include "store/recorder.h"
#include "store/run_queries.h"

namespace armbench {
namespace {

// A real run's header and summary (paper-arm3, proposed, 0.2 s).
const v1::GetRunResponse& SampleRun() {
  static const v1::GetRunResponse run = [] {
    scenarios::Scenario s = *scenarios::FindPreset("paper-arm3");
    s.options.duration = 0.2;
    auto sim = sim::Simulation::Create(s);
    v1::GetRunResponse out;
    *out.mutable_header() = server::BuildRunHeader("r000001", **sim, 100);
    *out.mutable_header()->mutable_provenance() =
        store::RunProvenanceOf(out.header().scenario(), absl::Now(), v1::RunContext());
    *out.mutable_summary() = config::SummaryToProto((*sim)->Run(nullptr));
    return out;
  }();
  return run;
}

std::string TempStore(const std::string& name) {
  const auto path = std::filesystem::temp_directory_path() / name;
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + suffix);
  return path.string();
}

// The record StoreEnded builds from a run's header and summary (server/store_calls.cc).
v1::GetRunResponse RecordOf(const v1::GetRunResponse& run, std::int64_t i) {
  v1::GetRunResponse record;
  v1::StoredRunEntry& e = *record.mutable_entry();
  e.set_run_id(absl::StrCat("bench-", i));
  e.set_server_run_id(run.header().run_id());
  e.set_start_time(run.header().provenance().start_time());
  e.set_end_time(store::IsoTimeUtc(absl::Now()));
  e.set_preset(run.header().scenario().preset());
  e.set_controller("proposed");
  e.set_label("proposed");
  e.set_reason(run.summary().reason());
  (*e.mutable_tags())["branch"] = "main";
  *e.mutable_metrics() = run.summary().metrics();
  *e.mutable_provenance() = run.header().provenance();
  *record.mutable_header() = run.header();
  *record.mutable_summary() = run.summary();
  return record;
}

std::unique_ptr<store::RunRecorder> Recorder(const std::string& name) {
  auto opened = store::Store::Open(TempStore(name));
  return *store::RunRecorder::Create(*std::move(opened), {});
}

void BM_StoreEndedRun(benchmark::State& state) {
  const v1::GetRunResponse& run = SampleRun();
  auto recorder = Recorder("armbench_bench_ended.db");
  std::vector<std::shared_future<absl::Status>> stored;
  std::int64_t i = 0;
  for (auto _ : state) {
    stored.push_back(recorder->Record(RecordOf(run, i++)));
    if (stored.size() == 1000) {  // the writer catches up outside the measured time
      state.PauseTiming();
      for (auto& s : stored) s.wait();
      stored.clear();
      state.ResumeTiming();
    }
  }
  for (auto& s : stored) s.wait();
  state.counters["header_bytes"] = static_cast<double>(run.header().ByteSizeLong());
}
BENCHMARK(BM_StoreEndedRun)->Unit(benchmark::kMicrosecond);

void BM_StoreCommitted(benchmark::State& state) {
  const v1::GetRunResponse& run = SampleRun();
  auto recorder = Recorder("armbench_bench_committed.db");
  std::int64_t i = 0;
  for (auto _ : state) {
    const absl::Status status = recorder->Record(RecordOf(run, i++)).get();
    if (!status.ok()) state.SkipWithError(std::string(status.message()).c_str());
  }
}
BENCHMARK(BM_StoreCommitted)->Unit(benchmark::kMicrosecond);

void BM_ListRunsPage(benchmark::State& state) {
  static const std::string path = [] {
    const std::string p = TempStore("armbench_bench_list.db");
    auto opened = store::Store::Open(p);
    const v1::GetRunResponse& run = SampleRun();
    const char* controllers[] = {"proposed", "proposed_known", "song_huang", "pd"};
    const char* branches[] = {"main", "topic-a", "topic-b"};
    std::vector<v1::GetRunResponse> batch;
    for (int i = 0; i < 10'000; ++i) {
      v1::GetRunResponse r = RecordOf(run, i);
      r.mutable_entry()->set_controller(controllers[i % 4]);
      r.mutable_entry()->set_label(controllers[i % 4]);
      (*r.mutable_entry()->mutable_tags())["branch"] = branches[(i / 4) % 3];
      (*r.mutable_entry()->mutable_tags())["commit"] = absl::StrCat("c", i / 12);
      r.mutable_entry()->set_start_time(
          store::IsoTimeUtc(absl::FromUnixSeconds(1798000000) + absl::Seconds(i)));
      batch.push_back(std::move(r));
      if (batch.size() == 500) {
        (void)(*opened)->Put(batch);
        batch.clear();
      }
    }
    return p;
  }();
  auto opened = store::Store::Open(path);
  v1::ListRunsRequest request;
  request.set_page_size(100);
  request.mutable_filter()->set_controller("proposed");
  (*request.mutable_filter()->mutable_tags())["branch"] = "main";
  for (auto _ : state) {
    auto page = store::ListRuns(**opened, request);
    if (!page.ok() || page->runs_size() != 100) state.SkipWithError("not a full page");
    benchmark::DoNotOptimize(page);
  }
}
BENCHMARK(BM_ListRunsPage)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace armbench
