#include "server/chunk_sink.h"

#include <gtest/gtest.h>

#include "controllers/state_info.h"
#include "scenarios/presets.h"

namespace armbench::server {
namespace {

using controllers::StateInfo;
using controllers::StateKind;
using controllers::Width;

constexpr StateInfo kStates[] = {
    {"s", Width::kPerJoint, {.position = 1, .time = -1}, StateKind::kDerived, "s"},
    {"zeta", Width::kScalar, {}, StateKind::kAdaptive, "ζ"},
    {"theta_hat", Width::kScalar, {}, StateKind::kAdaptive, "θ̂"},
};

std::vector<sim::SignalInfo> Signals(int m) {
  return sim::RunSignals(m, {"rad", "N·m"}, kStates);
}

// A sample whose every value encodes (sample k, signal c, component i) as 100·c + 10·k + i.
struct FakeSample {
  explicit FakeSample(int m) : signals(Signals(m)) {
    for (const sim::SignalInfo& s : signals) values.emplace_back(s.width);
    for (const std::vector<double>& v : values) pointers.push_back(v.data());
  }
  sim::SampleView View(int k) {
    for (std::size_t c = 0; c < values.size(); ++c) {
      for (std::size_t i = 0; i < values[c].size(); ++i) {
        values[c][i] = 100.0 * static_cast<double>(c) + 10 * k + static_cast<double>(i);
      }
    }
    return {pointers};
  }
  std::vector<sim::SignalInfo> signals;
  std::vector<std::vector<double>> values;
  std::vector<const double*> pointers;
};

TEST(ChunkSinkTest, ChunksAreColumnarRowMajorAndCoverEverySample) {
  std::vector<v1::SampleChunk> chunks;
  FakeSample x(2);
  ChunkSink sink(x.signals, 3, [&](v1::SampleChunk c) {
    chunks.push_back(std::move(c));
    return true;
  }, {});
  for (int k = 0; k < 7; ++k) ASSERT_TRUE(sink.OnSample(x.View(k)));
  ASSERT_TRUE(sink.Flush());
  ASSERT_EQ(chunks.size(), 3u);
  EXPECT_EQ(chunks[0].sample_count(), 3);
  EXPECT_EQ(chunks[2].sample_count(), 1);
  EXPECT_EQ(chunks[2].first_sample(), 6);
  ASSERT_EQ(chunks[0].columns_size(), static_cast<int>(x.signals.size()));
  for (int c = 0; c < chunks[1].columns_size(); ++c) {
    EXPECT_EQ(chunks[1].columns(c).name(), x.signals[static_cast<std::size_t>(c)].name);
  }
  const v1::SignalColumn& q = chunks[1].columns(1);
  EXPECT_EQ(q.name(), "q");
  ASSERT_EQ(q.values_size(), 6);
  EXPECT_EQ(q.values(0), 130);  // sample 3, joint 1
  EXPECT_EQ(q.values(1), 131);  // sample 3, joint 2
  EXPECT_EQ(q.values(2), 140);
  const int last = chunks[1].columns_size() - 1;
  EXPECT_EQ(chunks[1].columns(last).name(), "theta_hat");
  EXPECT_EQ(chunks[1].columns(last).values(2), 100 * last + 50);  // sample 5
}

// A diverged run's tail: the partial regular chunk goes first, then the tail's chunks, flagged
// and counted from 0, of the same size; nothing after a refused chunk.
TEST(ChunkSinkTest, TheDivergenceTailComesAfterTheRegularChunksFlagged) {
  std::vector<v1::SampleChunk> chunks;
  FakeSample x(2);
  ChunkSink sink(x.signals, 3, [&](v1::SampleChunk c) {
    chunks.push_back(std::move(c));
    return true;
  }, {});
  for (int k = 0; k < 4; ++k) ASSERT_TRUE(sink.OnSample(x.View(k)));
  for (int k = 4; k < 9; ++k) sink.OnTailSample(x.View(k));
  ASSERT_TRUE(sink.Flush());
  ASSERT_EQ(chunks.size(), 4u);
  EXPECT_FALSE(chunks[0].divergence_tail());
  EXPECT_FALSE(chunks[1].divergence_tail());
  EXPECT_EQ(chunks[1].first_sample(), 3);
  EXPECT_EQ(chunks[1].sample_count(), 1);
  EXPECT_TRUE(chunks[2].divergence_tail());
  EXPECT_EQ(chunks[2].first_sample(), 0);
  EXPECT_EQ(chunks[2].sample_count(), 3);
  EXPECT_TRUE(chunks[3].divergence_tail());
  EXPECT_EQ(chunks[3].first_sample(), 3);
  EXPECT_EQ(chunks[3].sample_count(), 2);
  EXPECT_EQ(chunks[2].columns(0).values(0), 40);  // t of sample 4, the tail's first
  EXPECT_EQ(chunks[3].columns(1).values(2), 180);  // q1 of sample 8, the tail's last

  int emitted = 0;
  ChunkSink refusing(x.signals, 2, [&](v1::SampleChunk) { return ++emitted < 1; }, {});
  EXPECT_TRUE(refusing.OnSample(x.View(0)));
  EXPECT_FALSE(refusing.OnSample(x.View(1)));  // refused: the client is gone
  for (int k = 2; k < 6; ++k) refusing.OnTailSample(x.View(k));
  EXPECT_FALSE(refusing.Flush());
  EXPECT_EQ(emitted, 1);
}

TEST(ChunkSinkTest, RefusedChunkOrCancellationStopsTheRun) {
  FakeSample x(1);
  ChunkSink refusing(x.signals, 2, [](v1::SampleChunk) { return false; }, {});
  EXPECT_TRUE(refusing.OnSample(x.View(0)));
  EXPECT_FALSE(refusing.OnSample(x.View(1)));
  bool cancelled = false;
  int emitted = 0;
  ChunkSink cancelling(x.signals, 2, [&](v1::SampleChunk) { return ++emitted > 0; },
                       [&] { return cancelled; });
  EXPECT_TRUE(cancelling.OnSample(x.View(0)));
  EXPECT_TRUE(cancelling.OnSample(x.View(1)));
  cancelled = true;
  EXPECT_TRUE(cancelling.OnSample(x.View(2)));
  // The chunk completed while cancelling is still sent (its samples are recorded and counted
  // by the summary), then the run stops.
  EXPECT_FALSE(cancelling.OnSample(x.View(3)));
  EXPECT_EQ(emitted, 2);
}

TEST(ChunkSinkTest, ChunkBytesCountEveryDouble) {
  // t, 11 loop vectors of 3 (4 of them envelopes), s of 3, zeta, theta_hat.
  EXPECT_EQ(ChunkSink::ChunkBytes(Signals(3), 1000), 8 * (1 + 11 * 3 + 3 + 2) * 1000);
}

TEST(DescribeRunTest, TheHeaderCarriesTheSimulationsSignalAndMetricTables) {
  scenarios::Scenario s = *scenarios::FindPreset("paper-mimo2");
  auto sim = sim::Simulation::Create(s);
  ASSERT_TRUE(sim.ok());
  v1::RunHeader header;
  DescribeRun(**sim, &header);
  ASSERT_EQ(header.signals_size(), static_cast<int>((*sim)->signals().size()));
  for (int i = 0; i < header.signals_size(); ++i) {
    const sim::SignalInfo& want = (*sim)->signals()[static_cast<std::size_t>(i)];
    EXPECT_EQ(header.signals(i).name(), want.name);
    EXPECT_EQ(header.signals(i).width(), want.width);
    EXPECT_EQ(header.signals(i).unit(), want.unit);
    EXPECT_EQ(header.signals(i).doc(), want.doc);
    EXPECT_EQ(header.signals(i).source() == v1::SIGNAL_SOURCE_LOOP,
              want.source == sim::SignalSource::kLoop);
  }
  EXPECT_EQ(header.signals(0).shape(), v1::SIGNAL_SHAPE_SCALAR);
  EXPECT_EQ(header.signals(1).shape(), v1::SIGNAL_SHAPE_PER_JOINT);
  EXPECT_EQ(header.signals(0).unit(), "s");
  EXPECT_EQ(header.signals(1).unit(), "");  // the MIMO example has no units
  ASSERT_EQ(header.metrics_size(), static_cast<int>((*sim)->metrics().size()));
  for (int i = 0; i < header.metrics_size(); ++i) {
    const sim::MetricInfo& want = (*sim)->metrics()[static_cast<std::size_t>(i)];
    EXPECT_EQ(header.metrics(i).name(), want.name);
    EXPECT_EQ(header.metrics(i).unit(), want.unit);
    EXPECT_EQ(header.metrics(i).lower_is_better(), want.lower_is_better);
    EXPECT_EQ(header.metrics(i).definition(), want.definition);
  }
}

}  // namespace
}  // namespace armbench::server
