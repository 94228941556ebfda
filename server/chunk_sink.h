#pragma once
// Recorded samples → columnar SampleChunks.

#include <cstdint>
#include <functional>
#include <vector>

#include "armbench/v1/armbench.pb.h"
#include "sim/simulation.h"

namespace armbench::server {

/// Collects samples into chunks of `chunk_samples`, one packed column per signal in
/// sim::Signals() order (vector signals row-major), and hands each full chunk to `emit`.
/// A false from `emit` or a true from `cancelled` (checked once per chunk) stops the run.
class ChunkSink final : public sim::SampleSink {
 public:
  using Emit = std::function<bool(v1::SampleChunk chunk)>;
  ChunkSink(int m, int chunk_samples, Emit emit, std::function<bool()> cancelled);

  bool OnSample(const sim::SampleView& sample) override;

  /// Emits the partial last chunk, if any; false when emit refused it.
  bool Flush();

  /// The bytes of a full chunk's sample data (8 bytes per double).
  static std::int64_t ChunkBytes(int m, int chunk_samples);

 private:
  void StartChunk();

  int m_;
  int chunk_samples_;
  Emit emit_;
  std::function<bool()> cancelled_;
  std::vector<sim::SignalInfo> signals_;
  std::int64_t next_sample_{0};
  v1::SampleChunk chunk_;
  std::vector<google::protobuf::RepeatedField<double>*> columns_;  // into chunk_
};

}  // namespace armbench::server
