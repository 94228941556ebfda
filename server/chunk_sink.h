#pragma once
// Recorded samples → columnar SampleChunks.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "armbench/v1/armbench.pb.h"
#include "sim/simulation.h"

namespace armbench::server {

/// Collects samples into chunks of `chunk_samples`, one packed column per signal of the run
/// (Simulation::signals(), per-joint signals row-major), and hands each full chunk to `emit`.
/// A false from `emit` or a true from `cancelled` (checked once per chunk) stops the run.
class ChunkSink final : public sim::SampleSink {
 public:
  using Emit = std::function<bool(v1::SampleChunk chunk)>;
  ChunkSink(std::vector<sim::SignalInfo> signals, int chunk_samples, Emit emit,
            std::function<bool()> cancelled);

  bool OnSample(const sim::SampleView& sample) override;
  /// The divergence tail: the regular chunk in progress is emitted first, then the tail's go in
  /// chunks of the same size with divergence_tail set (first_sample counting within the tail).
  void OnTailSample(const sim::SampleView& sample) override;

  /// Emits the partial last chunk, if any; false when emit refused it.
  bool Flush();

  /// The bytes of a full chunk's sample data (8 bytes per double).
  static std::int64_t ChunkBytes(std::span<const sim::SignalInfo> signals, int chunk_samples);

 private:
  void StartChunk();
  void Append(const sim::SampleView& sample);

  std::vector<sim::SignalInfo> signals_;
  int chunk_samples_;
  Emit emit_;
  std::function<bool()> cancelled_;
  std::int64_t next_sample_{0};
  bool in_tail_{false};  // the chunks are the divergence tail's from here on
  bool refused_{false};  // emit refused a chunk: the client is gone, send no more
  v1::SampleChunk chunk_;
  std::vector<google::protobuf::RepeatedField<double>*> columns_;  // into chunk_
};

/// The run's signals and metrics, from the simulation's tables, into its header.
void DescribeRun(const sim::Simulation& sim, v1::RunHeader* header);

}  // namespace armbench::server
