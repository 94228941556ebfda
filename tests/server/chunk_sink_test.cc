#include "server/chunk_sink.h"

#include <gtest/gtest.h>

namespace armbench::server {
namespace {

// A sample whose every value encodes (sample k, signal slot).
struct FakeSample {
  explicit FakeSample(int m) {
    for (Eigen::VectorXd* v : {&q, &dq, &q_ref, &e, &s, &u, &u_a, &rho}) v->setZero(m);
  }
  sim::SampleView View(double k) {
    t = k;
    for (Eigen::Index i = 0; i < q.size(); ++i) q[i] = 10 * k + static_cast<double>(i);
    u_a = -q;
    return {t, q, dq, q_ref, e, s, u, u_a, rho, k, 2 * k, 3 * k};
  }
  double t{0};
  Eigen::VectorXd q, dq, q_ref, e, s, u, u_a, rho;
};

TEST(ChunkSinkTest, ChunksAreColumnarRowMajorAndCoverEverySample) {
  std::vector<v1::SampleChunk> chunks;
  ChunkSink sink(2, 3, [&](v1::SampleChunk c) {
    chunks.push_back(std::move(c));
    return true;
  }, {});
  FakeSample x(2);
  for (int k = 0; k < 7; ++k) ASSERT_TRUE(sink.OnSample(x.View(k)));
  ASSERT_TRUE(sink.Flush());
  ASSERT_EQ(chunks.size(), 3u);
  EXPECT_EQ(chunks[0].sample_count(), 3);
  EXPECT_EQ(chunks[2].sample_count(), 1);
  EXPECT_EQ(chunks[2].first_sample(), 6);
  const v1::SignalColumn& q = chunks[1].columns(1);
  EXPECT_EQ(q.name(), "q");
  ASSERT_EQ(q.values_size(), 6);
  EXPECT_EQ(q.values(0), 30);  // sample 3, joint 1
  EXPECT_EQ(q.values(1), 31);  // sample 3, joint 2
  EXPECT_EQ(q.values(2), 40);
  EXPECT_EQ(chunks[1].columns(7).name(), "u_a");
  EXPECT_EQ(chunks[1].columns(7).values(1), -31);
  EXPECT_EQ(chunks[1].columns(10).name(), "theta_hat");
  EXPECT_EQ(chunks[1].columns(10).values(2), 10);
  EXPECT_EQ(chunks[0].columns_size(), static_cast<int>(sim::Signals(2).size()));
}

TEST(ChunkSinkTest, RefusedChunkOrCancellationStopsTheRun) {
  ChunkSink refusing(1, 2, [](v1::SampleChunk) { return false; }, {});
  FakeSample x(1);
  EXPECT_TRUE(refusing.OnSample(x.View(0)));
  EXPECT_FALSE(refusing.OnSample(x.View(1)));
  bool cancelled = false;
  int emitted = 0;
  ChunkSink cancelling(1, 2, [&](v1::SampleChunk) { return ++emitted > 0; },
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
  EXPECT_EQ(ChunkSink::ChunkBytes(3, 1000), 8 * 28 * 1000);
}

}  // namespace
}  // namespace armbench::server
