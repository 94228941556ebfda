#pragma once
// A built run's first message: its id, resolved scenario, signals and sizes.

#include <cstdint>
#include <span>
#include <string>

#include "armbench/v1/armbench.pb.h"
#include "sim/simulation.h"

namespace armbench::server {

/// Samples per chunk for a run recording `signals`: the request's `asked`, lowered so a chunk's
/// sample data stays within `max_chunk_bytes` (at least one sample).
int ChunkSamplesFor(std::span<const sim::SignalInfo> signals, int asked,
                    std::int64_t max_chunk_bytes);

/// The RunHeader of a built simulation.
v1::RunHeader BuildRunHeader(const std::string& run_id, const sim::Simulation& sim,
                             int chunk_samples);

}  // namespace armbench::server
