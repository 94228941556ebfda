#include "server/chunk_sink.h"

#include <algorithm>
#include <utility>

namespace armbench::server {
namespace {

// Appends v (n values) to a column reserved for the whole chunk.
void Append(google::protobuf::RepeatedField<double>* column, const double* v, int n) {
  std::copy_n(v, n, column->AddNAlreadyReserved(n));
}

}  // namespace

ChunkSink::ChunkSink(int m, int chunk_samples, Emit emit, std::function<bool()> cancelled)
    : m_(m),
      chunk_samples_(std::max(1, chunk_samples)),
      emit_(std::move(emit)),
      cancelled_(std::move(cancelled)),
      signals_(sim::Signals(m)) {
  StartChunk();
}

std::int64_t ChunkSink::ChunkBytes(int m, int chunk_samples) {
  std::int64_t width = 0;
  for (const sim::SignalInfo& s : sim::Signals(m)) width += s.width;
  return 8 * width * chunk_samples;
}

void ChunkSink::StartChunk() {
  chunk_ = v1::SampleChunk();
  chunk_.set_first_sample(next_sample_);
  columns_.clear();
  for (const sim::SignalInfo& s : signals_) {
    v1::SignalColumn* column = chunk_.add_columns();
    column->set_name(std::string(s.name));
    column->mutable_values()->Reserve(s.width * chunk_samples_);
    columns_.push_back(column->mutable_values());
  }
}

bool ChunkSink::OnSample(const sim::SampleView& x) {
  // The order of sim::Signals(): t, q, dq, q_ref, e, s, u, u_a, rho, zeta, theta_hat, hbar.
  const double* scalars_head[] = {&x.t};
  const Eigen::VectorXd* vectors[] = {&x.q, &x.dq, &x.q_ref, &x.e, &x.s, &x.u, &x.u_a, &x.rho};
  const double scalars_tail[] = {x.zeta, x.theta_hat, x.hbar};
  std::size_t c = 0;
  for (const double* v : scalars_head) Append(columns_[c++], v, 1);
  for (const Eigen::VectorXd* v : vectors) Append(columns_[c++], v->data(), m_);
  for (const double& v : scalars_tail) Append(columns_[c++], &v, 1);
  ++next_sample_;
  chunk_.set_sample_count(chunk_.sample_count() + 1);
  if (chunk_.sample_count() < chunk_samples_) return true;
  // A full chunk is sent even when the run is being cancelled: its samples are recorded (the
  // summary counts them), so they must reach the client before the summary does.
  const bool accepted = emit_(std::move(chunk_));
  StartChunk();
  return accepted && !(cancelled_ && cancelled_());
}

bool ChunkSink::Flush() {
  if (chunk_.sample_count() == 0) return true;
  const bool accepted = emit_(std::move(chunk_));
  StartChunk();
  return accepted;
}

}  // namespace armbench::server
