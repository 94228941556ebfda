// A run's header: what the built simulation is, and chunks within the server's byte bound.

#include "server/run_header.h"

#include <gtest/gtest.h>

#include "scenarios/presets.h"
#include "server/chunk_sink.h"
#include "server/status.h"

namespace armbench::server {
namespace {

TEST(RunHeaderTest, ChunkSamplesStayWithinTheByteBoundAndAtLeastOne) {
  scenarios::Scenario s = *scenarios::FindPreset("paper-arm3");
  s.options.duration = 0.01;
  auto sim = sim::Simulation::Create(s);
  ASSERT_TRUE(sim.ok()) << sim.status();
  const auto& signals = (*sim)->signals();
  const std::int64_t per_sample = ChunkSink::ChunkBytes(signals, 1);
  EXPECT_EQ(ChunkSamplesFor(signals, 1000, 1 << 20), 1000);
  EXPECT_EQ(ChunkSamplesFor(signals, 1000, 10 * per_sample), 10);
  EXPECT_EQ(ChunkSamplesFor(signals, 1000, per_sample / 2), 1);
  EXPECT_EQ(ChunkSamplesFor(signals, 0, 1 << 20), 1);
}

TEST(RunHeaderTest, DescribesTheBuiltSimulation) {
  scenarios::Scenario s = *scenarios::FindPreset("paper-arm3");
  s.options.duration = 0.01;
  auto sim = sim::Simulation::Create(s);
  ASSERT_TRUE(sim.ok()) << sim.status();
  const v1::RunHeader h = BuildRunHeader("r000042", **sim, 7);
  EXPECT_EQ(h.run_id(), "r000042");
  EXPECT_EQ(h.dof(), 3);
  EXPECT_EQ(h.total_steps(), (*sim)->total_steps());
  EXPECT_EQ(h.expected_samples(), (*sim)->expected_samples());
  EXPECT_EQ(h.chunk_samples(), 7);
  EXPECT_EQ(h.scenario().options().chunk_samples(), 7);
  EXPECT_EQ(h.server_version(), ServerVersion());
  ASSERT_EQ(h.signals_size(), static_cast<int>((*sim)->signals().size()));
  for (int i = 0; i < h.signals_size(); ++i) {
    EXPECT_EQ(h.signals(i).name(), (*sim)->signals()[static_cast<std::size_t>(i)].name);
    EXPECT_EQ(h.signals(i).unit(), (*sim)->signals()[static_cast<std::size_t>(i)].unit);
  }
  EXPECT_EQ(h.metrics_size(), static_cast<int>((*sim)->metrics().size()));
}

}  // namespace
}  // namespace armbench::server
