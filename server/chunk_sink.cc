#include "server/chunk_sink.h"

#include <algorithm>
#include <utility>

namespace armbench::server {
namespace {

// Appends v (n values) to a column reserved for the whole chunk.
void AppendValues(google::protobuf::RepeatedField<double>* column, const double* v, int n) {
  std::copy_n(v, n, column->AddNAlreadyReserved(n));
}

}  // namespace

ChunkSink::ChunkSink(std::vector<sim::SignalInfo> signals, int chunk_samples, Emit emit,
                     std::function<bool()> cancelled)
    : signals_(std::move(signals)),
      chunk_samples_(std::max(1, chunk_samples)),
      emit_(std::move(emit)),
      cancelled_(std::move(cancelled)) {
  StartChunk();
}

std::int64_t ChunkSink::ChunkBytes(std::span<const sim::SignalInfo> signals, int chunk_samples) {
  return 8 * static_cast<std::int64_t>(sim::SampleWidth(signals)) * chunk_samples;
}

void ChunkSink::StartChunk() {
  chunk_ = v1::SampleChunk();
  chunk_.set_first_sample(next_sample_);
  chunk_.set_divergence_tail(in_tail_);
  columns_.clear();
  for (const sim::SignalInfo& s : signals_) {
    v1::SignalColumn* column = chunk_.add_columns();
    column->set_name(std::string(s.name));
    column->mutable_values()->Reserve(s.width * chunk_samples_);
    columns_.push_back(column->mutable_values());
  }
}

void ChunkSink::Append(const sim::SampleView& x) {
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    AppendValues(columns_[c], x.values[c], signals_[c].width);
  }
  ++next_sample_;
  chunk_.set_sample_count(chunk_.sample_count() + 1);
}

bool ChunkSink::OnSample(const sim::SampleView& x) {
  Append(x);
  if (chunk_.sample_count() < chunk_samples_) return true;
  // A full chunk is sent even when the run is being cancelled: its samples are recorded (the
  // summary counts them), so they must reach the client before the summary does.
  const bool accepted = emit_(std::move(chunk_));
  refused_ = refused_ || !accepted;
  StartChunk();
  return accepted && !(cancelled_ && cancelled_());
}

void ChunkSink::OnTailSample(const sim::SampleView& x) {
  if (refused_) return;
  if (!in_tail_) {
    // The regular samples end here: their last chunk goes first, the tail counts from 0.
    if (!Flush()) return;
    in_tail_ = true;
    next_sample_ = 0;
    StartChunk();
  }
  Append(x);
  if (chunk_.sample_count() < chunk_samples_) return;
  Flush();
}

bool ChunkSink::Flush() {
  if (refused_) return false;
  if (chunk_.sample_count() == 0) return true;
  const bool accepted = emit_(std::move(chunk_));
  refused_ = refused_ || !accepted;
  StartChunk();
  return accepted;
}

void DescribeRun(const sim::Simulation& sim, v1::RunHeader* header) {
  for (const sim::SignalInfo& signal : sim.signals()) {
    v1::SignalInfo* info = header->add_signals();
    info->set_name(signal.name);
    info->set_width(signal.width);
    info->set_unit(signal.unit);
    info->set_doc(signal.doc);
    info->set_shape(signal.shape == controllers::Width::kScalar ? v1::SIGNAL_SHAPE_SCALAR
                                                                : v1::SIGNAL_SHAPE_PER_JOINT);
    info->set_source(signal.source == sim::SignalSource::kLoop ? v1::SIGNAL_SOURCE_LOOP
                                                               : v1::SIGNAL_SOURCE_CONTROLLER);
  }
  for (const sim::MetricInfo& metric : sim.metrics()) {
    v1::MetricInfo* info = header->add_metrics();
    info->set_name(metric.name);
    info->set_unit(metric.unit);
    info->set_lower_is_better(metric.lower_is_better);
    info->set_definition(metric.definition);
  }
}

}  // namespace armbench::server
