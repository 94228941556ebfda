// The server's options check themselves, one bound per field, in the wording the flags use; the
// server refuses options that fail, and the pool refuses sizes it would otherwise clamp.
#include "server/options.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "server/server.h"
#include "server/worker_pool.h"
#include "tests/server/test_server.h"

namespace armbench::server {
namespace {

using ::testing::HasSubstr;

// One bound: the flag, a value just outside it with the message it gets, and the bound itself
// (which passes).
struct BoundCase {
  std::string flag;
  std::function<void(ServerOptions&, double)> set;
  double outside;
  std::string message;
  double at_bound;
};

// Written out here, not read from the table: the table is what is tested.
std::vector<BoundCase> Cases() {
  const auto i = [](int ServerOptions::*f) {
    return [f](ServerOptions& o, double v) { o.*f = static_cast<int>(v); };
  };
  const auto l = [](std::int64_t ServerOptions::*f) {
    return [f](ServerOptions& o, double v) { o.*f = static_cast<std::int64_t>(v); };
  };
  const auto d = [](double ServerOptions::*f) {
    return [f](ServerOptions& o, double v) { o.*f = v; };
  };
  using O = ServerOptions;
  return {
      {"--workers", i(&O::workers), 0, "--workers: must be >= 1, got 0", 1},
      {"--max-queue", i(&O::max_queue), -1, "--max-queue: must be >= 0, got -1", 0},
      {"--max-queue-per-connection", i(&O::max_queue_per_connection), -2,
       "--max-queue-per-connection: must be >= -1, got -2", -1},
      {"--max-duration", d(&O::max_duration), 0, "--max-duration: must be > 0, got 0", 1e-9},
      {"--max-steps", l(&O::max_steps), 0, "--max-steps: must be >= 1, got 0", 1},
      {"--grace-period", d(&O::grace_period), -0.5, "--grace-period: must be >= 0, got -0.5", 0},
      {"--stall-timeout", d(&O::stall_timeout), -1, "--stall-timeout: must be >= 0, got -1", 0},
      {"--max-request-bytes", i(&O::max_request_bytes), 0,
       "--max-request-bytes: must be >= 1, got 0", 1},
      {"--max-chunk-bytes", i(&O::max_chunk_bytes), 0, "--max-chunk-bytes: must be >= 1, got 0",
       1},
      {"--max-compare-runs", i(&O::max_compare_runs), 0,
       "--max-compare-runs: must be >= 1, got 0", 1},
      {"--max-sweep-runs", i(&O::max_sweep_runs), -3, "--max-sweep-runs: must be >= 1, got -3",
       1},
      {"--max-sweep-steps", l(&O::max_sweep_steps), 0, "--max-sweep-steps: must be >= 1, got 0",
       1},
      {"--max-joints", i(&O::max_joints), 0, "--max-joints: must be >= 1, got 0", 1},
      {"--max-connection-idle", d(&O::max_connection_idle), 0,
       "--max-connection-idle: must be > 0, got 0", 0.001},
      {"--handshake-timeout", d(&O::handshake_timeout), -1,
       "--handshake-timeout: must be > 0, got -1", 0.001},
      {"--max-streams-per-connection", i(&O::max_streams_per_connection), 0,
       "--max-streams-per-connection: must be >= 1, got 0", 1},
      {"--max-free-heap", i(&O::max_free_heap_mb), 0, "--max-free-heap: must be >= 1, got 0", 1},
      {"--store-retention", d(&O::store_retention_days), -1,
       "--store-retention: must be >= 0, got -1", 0},
      {"--http-idle-timeout", d(&O::http_idle_timeout), 0,
       "--http-idle-timeout: must be > 0, got 0", 0.001},
      {"--http-max-requests", i(&O::http_max_requests), 0,
       "--http-max-requests: must be >= 1, got 0", 1},
  };
}

TEST(ServerOptionsTest, TheDefaultsAreValid) { EXPECT_TRUE(ServerOptions{}.Validate().ok()); }

TEST(ServerOptionsTest, EachBoundRefusesTheValueOutsideItNamingTheFlagAndAcceptsTheBound) {
  for (const BoundCase& c : Cases()) {
    ServerOptions o;
    c.set(o, c.outside);
    const absl::Status refused = o.Validate();
    EXPECT_EQ(refused.code(), absl::StatusCode::kInvalidArgument) << c.flag;
    EXPECT_EQ(refused.message(), c.message) << c.flag;
    c.set(o, c.at_bound);
    EXPECT_TRUE(o.Validate().ok()) << c.flag << ": " << o.Validate();
  }
}

TEST(ServerOptionsTest, EveryBoundedOptionHasItsCaseAndEveryCaseItsRow) {
  std::set<std::string> rows, cases;
  for (const ServerOptionBound& bound : ServerOptionBounds()) rows.emplace(bound.flag);
  for (const BoundCase& c : Cases()) cases.insert(c.flag);
  EXPECT_EQ(rows, cases);
  for (const BoundCase& c : Cases()) EXPECT_NE(FindServerOptionBound(c.flag), nullptr) << c.flag;
  EXPECT_EQ(FindServerOptionBound("--listen"), nullptr);  // checked by ParseListenAddress
}

TEST(ServerOptionsTest, TheDashboardNeedsAHostPortAndAStore) {
  ServerOptions o;
  o.http = "127.0.0.1:8080";
  EXPECT_EQ(o.Validate().message(),
            "--http: needs --store (the dashboard shows the results store)");
  o.store = "results.db";
  EXPECT_TRUE(o.Validate().ok()) << o.Validate();
  o.http = "127.0.0.1";
  EXPECT_THAT(o.Validate().message(), HasSubstr("--http: must be host:port"));
}

TEST(ServerOptionsTest, ARealOptionMustBeFinite) {
  for (const double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    ServerOptions o;
    o.grace_period = bad;  // a duration_cast of inf is undefined
    EXPECT_THAT(o.Validate().message(), HasSubstr("--grace-period: must be finite, got"));
    o = ServerOptions{};
    o.max_duration = bad;
    EXPECT_THAT(o.Validate().message(), HasSubstr("--max-duration: must be finite, got"));
  }
}

TEST(ServerOptionsTest, TheListenAddressIsHostAndPortOrEmpty) {
  ServerOptions o;
  o.listen = "";  // in-process only
  EXPECT_TRUE(o.Validate().ok());
  o.listen = "127.0.0.1";
  EXPECT_THAT(o.Validate().message(), HasSubstr("--listen: must be host:port"));
  o.listen = "127.0.0.1:99999";
  EXPECT_THAT(o.Validate().message(), HasSubstr("--listen: "));
}

TEST(ServerOptionsTest, TheBoundsReadAsTheFlagsHelpSaysThem) {
  EXPECT_EQ(FindServerOptionBound("--workers")->Text(), ">= 1");
  EXPECT_EQ(FindServerOptionBound("--max-duration")->Text(), "> 0");
  EXPECT_EQ(FindServerOptionBound("--grace-period")->Text(), ">= 0");
}

TEST(ServerOptionsTest, AServerWithOptionsOutOfBoundsDoesNotStart) {
  ServerOptions o = testing::TestOptions();
  o.workers = 0;
  auto server = Server::Start(o);
  ASSERT_FALSE(server.ok());
  EXPECT_EQ(server.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(server.status().message(), "--workers: must be >= 1, got 0");
  o = testing::TestOptions();
  o.max_queue = -1;  // refused, not clamped to 0
  EXPECT_EQ(Server::Start(o).status().message(), "--max-queue: must be >= 0, got -1");
}

TEST(WorkerPoolCreate, RefusesTheSizesItUsedToClamp) {
  auto none = WorkerPool::Create(0, 4);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(none.status().message(), "workers: must be >= 1, got 0");
  EXPECT_EQ(WorkerPool::Create(2, -1).status().message(), "max_queue: must be >= 0, got -1");
  auto pool = WorkerPool::Create(1, 0);
  ASSERT_TRUE(pool.ok()) << pool.status();
  EXPECT_EQ((*pool)->workers(), 1);
  EXPECT_EQ((*pool)->max_queue(), 0);
}

}  // namespace
}  // namespace armbench::server
