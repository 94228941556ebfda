#include "server/run_header.h"

#include <algorithm>

#include "config/translate.h"
#include "server/chunk_sink.h"
#include "server/status.h"

namespace armbench::server {

int ChunkSamplesFor(std::span<const sim::SignalInfo> signals, int asked,
                    std::int64_t max_chunk_bytes) {
  const std::int64_t bytes_per_sample = ChunkSink::ChunkBytes(signals, 1);
  return static_cast<int>(
      std::clamp<std::int64_t>(max_chunk_bytes / bytes_per_sample, 1, std::max(1, asked)));
}

v1::RunHeader BuildRunHeader(const std::string& run_id, const sim::Simulation& sim,
                             int chunk_samples) {
  const int m = sim.dof();
  v1::RunHeader h;
  h.set_run_id(run_id);
  *h.mutable_scenario() = config::ScenarioToProto(sim.scenario(), chunk_samples);
  DescribeRun(sim, &h);
  h.set_server_version(ServerVersion());
  h.set_dof(m);
  h.set_total_steps(sim.total_steps());
  h.set_expected_samples(sim.expected_samples());
  h.set_chunk_samples(chunk_samples);
  h.set_divergence_tail_steps(sim::kDivergenceTailSteps);
  for (const std::string& warning : sim.warnings()) h.add_warnings(warning);
  return h;
}

}  // namespace armbench::server
