// armbench_dashboard_fill: copies a store's runs into many, for bench/dashboard_timing.py's
// leaderboard over 10,000 stored runs (simulating that many would take hours).
//
//   armbench_dashboard_fill FROM TO N
//
// Each copy is one of FROM's runs (round robin, without samples) under a new id, started one
// second after the previous copy, so that the copies are the newest and ordered.

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "store/run_queries.h"
#include "store/store.h"

int main(int argc, char** argv) {
  using armbench::store::Store;
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s FROM_STORE TO_STORE N\n", argv[0]);
    return 2;
  }
  const long n = std::strtol(argv[3], nullptr, 10);
  auto from = Store::Open(argv[1]);
  auto to = Store::Open(argv[2]);
  if (!from.ok() || !to.ok()) {
    std::fprintf(stderr, "%s\n", std::string((from.ok() ? to : from).status().message()).c_str());
    return 1;
  }
  armbench::v1::ListRunsRequest list;
  list.set_page_size(armbench::store::kMaxPageSize);
  auto listed = armbench::store::ListRuns(**from, list);
  if (!listed.ok() || listed->runs_size() == 0) {
    std::fprintf(stderr, "no run to copy in %s\n", argv[1]);
    return 1;
  }
  std::vector<armbench::v1::GetRunResponse> templates;
  for (const auto& entry : listed->runs()) {
    auto run = (*from)->Get(entry.run_id());
    if (!run.ok()) return 1;
    run->clear_chunks();
    templates.push_back(*std::move(run));
  }
  constexpr long kBatch = 500;
  for (long first = 0; first < n; first += kBatch) {
    std::vector<armbench::v1::GetRunResponse> batch;
    for (long i = first; i < std::min(n, first + kBatch); ++i) {
      armbench::v1::GetRunResponse run = templates[static_cast<std::size_t>(i) % templates.size()];
      const std::string id = absl::StrFormat("copy%06d", i);
      const std::string time = absl::StrFormat("2030-01-%02dT%02d:%02d:%02d.000Z", 1 + i / 86400,
                                               (i / 3600) % 24, (i / 60) % 60, i % 60);
      run.mutable_entry()->set_run_id(id);
      run.mutable_entry()->set_start_time(time);
      run.mutable_entry()->set_end_time(time);
      run.mutable_header()->set_stored_run_id(id);
      batch.push_back(std::move(run));
    }
    if (auto s = (*to)->Put(batch); !s.ok()) {
      std::fprintf(stderr, "%s\n", std::string(s.message()).c_str());
      return 1;
    }
  }
  std::printf("%ld runs copied into %s\n", n, argv[2]);
  return 0;
}
