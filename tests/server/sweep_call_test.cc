// The Sweep RPC: every run answered once with its point, the same summaries as Simulate, runs
// validated before any starts, admission bounded, cancellation; the request bounds, a throw
// inside a run, and shutdown delivering every point that ran.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <latch>
#include <new>
#include <set>
#include <thread>

#include "absl/strings/str_cat.h"
#include "tests/server/test_server.h"

namespace armbench::server {
namespace {

using ::testing::HasSubstr;
using testing::ShortArm3;
using testing::TestOptions;

v1::SimulateRequest ShortMimo2(double duration, double k) {
  v1::SimulateRequest r;
  r.set_preset("paper-mimo2");
  r.mutable_options()->set_duration(duration);
  r.mutable_controller()->mutable_proposed()->set_k(k);
  return r;
}

v1::SweepRun SweepRunOf(std::int64_t point, const std::string& variant, v1::SimulateRequest request) {
  v1::SweepRun run;
  run.set_point(point);
  run.set_variant(variant);
  run.set_key(absl::StrCat("key", point, variant));
  v1::StudyCoordinate* c = run.add_coordinates();
  c->set_name("k");
  c->set_value(absl::StrCat(point));
  *run.mutable_request() = std::move(request);
  return run;
}

struct SweepResult {
  grpc::Status status;
  std::vector<v1::SweepResponse> responses;
};

SweepResult Sweep(v1::ArmBench::Stub& stub, const v1::SweepRequest& request,
                  grpc::ClientContext* context = nullptr) {
  grpc::ClientContext local;
  SweepResult out;
  auto reader = stub.Sweep(context != nullptr ? context : &local, request);
  v1::SweepResponse r;
  while (reader->Read(&r)) out.responses.push_back(r);
  out.status = reader->Finish();
  return out;
}

TEST(SweepTest, AnswersEveryRunOnceWithItsPointAndTheSameSummaryAsSimulate) {
  auto server = testing::StartServer(TestOptions());  // 2 workers, queue 2
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  v1::SweepRequest request;
  for (int i = 0; i < 7; ++i) {  // more runs than workers + queue: the call feeds the pool
    *request.add_runs() = SweepRunOf(i, i % 2 ? "odd" : "even", ShortMimo2(0.2, 50.0 + 10.0 * i));
  }
  const SweepResult got = Sweep(*stub, request);
  ASSERT_TRUE(got.status.ok()) << got.status.error_message();
  ASSERT_EQ(got.responses.size(), 7u);
  std::set<std::int64_t> points;
  for (const v1::SweepResponse& r : got.responses) {
    EXPECT_TRUE(points.insert(r.point()).second) << "point " << r.point() << " twice";
    EXPECT_EQ(r.variant(), r.point() % 2 ? "odd" : "even");
    EXPECT_EQ(r.key(), absl::StrCat("key", r.point(), r.variant()));
    ASSERT_EQ(r.coordinates_size(), 1);
    EXPECT_EQ(r.coordinates(0).value(), absl::StrCat(r.point()));
    EXPECT_EQ(r.summary().reason(), v1::END_REASON_COMPLETED);
    EXPECT_EQ(r.header().scenario().controller().proposed().k(),
              50.0 + 10.0 * static_cast<double>(r.point()));
  }
  // Point 3 as a plain summary-only Simulate: the same metrics, bit for bit.
  v1::SimulateRequest alone = ShortMimo2(0.2, 80.0);
  alone.set_summary_only(true);
  const auto simulated = testing::Simulate(*stub, alone);
  ASSERT_TRUE(simulated.status.ok());
  for (const v1::SweepResponse& r : got.responses) {
    if (r.point() != 3) continue;
    EXPECT_EQ(r.summary().metrics().at("rms_e"), simulated.run.summary.metrics().at("rms_e"));
    EXPECT_EQ(r.summary().steps(), simulated.run.summary.steps());
  }
}

TEST(SweepTest, ABadRunRefusesTheWholeCallNamingItsIndex) {
  auto server = testing::StartServer(TestOptions());
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  v1::SweepRequest request;
  *request.add_runs() = SweepRunOf(0, "a", ShortMimo2(0.2, 50));
  *request.add_runs() = SweepRunOf(1, "a", ShortMimo2(0.2, -1));
  const SweepResult got = Sweep(*stub, request);
  EXPECT_EQ(got.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(got.status.error_message(), "runs[1].request.controller.proposed.k: must be > 0, got -1");
  EXPECT_TRUE(got.responses.empty());

  v1::SweepRequest too_long;
  *too_long.add_runs() = SweepRunOf(0, "a", ShortMimo2(100.0, 50));  // over --max-duration 60
  const SweepResult limited = Sweep(*stub, too_long);
  EXPECT_EQ(limited.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(limited.status.error_message(), HasSubstr("runs[0].request.options.duration"));

  const SweepResult empty = Sweep(*stub, v1::SweepRequest());
  EXPECT_EQ(empty.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(empty.status.error_message(), "runs: must have >= 1 run, got 0");
}

TEST(SweepTest, MoreRunsThanTheServerLimitAreRefusedBeforeAnyStarts) {
  ServerOptions o = TestOptions();
  o.max_sweep_runs = 3;
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  v1::SweepRequest request;
  for (int i = 0; i < 4; ++i) *request.add_runs() = SweepRunOf(i, "a", ShortMimo2(0.1, 50));
  const SweepResult got = Sweep(*stub, request);
  EXPECT_EQ(got.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(got.status.error_message(),
            "runs: must have <= 3 runs (server limit --max-sweep-runs), got 4");
}

TEST(SweepTest, ABusyServerRefusesAtOnce) {
  ServerOptions o = TestOptions();
  o.workers = 1;
  o.max_queue = 0;
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  // A long run holds the only worker.
  grpc::ClientContext hold;
  v1::SimulateRequest long_run = ShortArm3(50.0);
  long_run.set_summary_only(true);
  auto reader = stub->Simulate(&hold, long_run);
  v1::SimulateResponse header;
  ASSERT_TRUE(reader->Read(&header));  // admitted and running
  v1::SweepRequest request;
  *request.add_runs() = SweepRunOf(0, "a", ShortMimo2(0.1, 50));
  const SweepResult got = Sweep(*stub, request);
  EXPECT_EQ(got.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(got.status.error_message(), HasSubstr("server busy"));
  hold.TryCancel();
  v1::SimulateResponse rest;
  while (reader->Read(&rest)) {
  }
  reader->Finish();
}

TEST(SweepTest, ACancelledSweepEndsPromptlyAndFreesTheWorkers) {
  auto server = testing::StartServer(TestOptions());
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  v1::SweepRequest request;
  for (int i = 0; i < 20; ++i) {
    v1::SimulateRequest r = ShortArm3(50.0);  // far longer than the test
    *request.add_runs() = SweepRunOf(i, "a", r);
  }
  grpc::ClientContext context;
  std::thread cancel([&] {  // once the runs compute
    EXPECT_TRUE(server->service().pool().WaitUntil(
        [](const WorkerPool::Counts& c) { return c.running > 0; },
        std::chrono::steady_clock::now() + std::chrono::seconds(30)));
    context.TryCancel();
  });
  const auto start = std::chrono::steady_clock::now();
  const SweepResult got = Sweep(*stub, request, &context);
  cancel.join();
  EXPECT_EQ(got.status.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(20));
  EXPECT_TRUE(server->service().WaitIdle(std::chrono::steady_clock::now() + std::chrono::seconds(10)));
  EXPECT_EQ(server->service().pool().pending(), 0);
}

// Each run is bounded as a request of its own, under its path, before anything is resolved:
// its `set` entries and its fault segments.
TEST(SweepTest, EachRunsListsAreBoundedNamingTheRun) {
  auto server = testing::StartServer(TestOptions());
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  v1::SweepRequest sets;
  *sets.add_runs() = SweepRunOf(0, "a", ShortMimo2(0.1, 50));
  v1::SimulateRequest many_sets = ShortMimo2(0.1, 50);
  for (int i = 0; i < 65; ++i) many_sets.add_set("options.duration=0.1");
  *sets.add_runs() = SweepRunOf(1, "a", many_sets);
  const SweepResult refused = Sweep(*stub, sets);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(refused.status.error_message(),
            "runs[1].request.set: must have <= 64 entries (server limit), got 65");
  EXPECT_TRUE(refused.responses.empty());

  v1::SweepRequest segments;
  v1::SimulateRequest faulty = ShortMimo2(0.1, 50);
  auto* actuator = faulty.mutable_faults()->add_actuators();
  for (int i = 0; i < 257; ++i) actuator->add_segments()->set_rho("0.5");
  *segments.add_runs() = SweepRunOf(0, "a", faulty);
  const SweepResult too_many = Sweep(*stub, segments);
  EXPECT_EQ(too_many.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(too_many.status.error_message(),
              HasSubstr("runs[0].request.faults.actuators[0].segments: must have <= 256"));

  // A `set` entry's own expansion is bounded too (checked again once applied).
  v1::SweepRequest steps;
  v1::SimulateRequest long_run = ShortMimo2(0.1, 50);
  long_run.add_set("options.duration=1000");  // over --max-duration 60
  *steps.add_runs() = SweepRunOf(0, "a", long_run);
  const SweepResult costly = Sweep(*stub, steps);
  EXPECT_EQ(costly.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(costly.status.error_message(), HasSubstr("runs[0].request.options.duration"));
}

// A throw inside one run (standing for bad_alloc) ends the sweep INTERNAL naming the run, and
// the server goes on serving.
TEST(SweepTest, AThrowInsideARunEndsTheSweepInternalAndTheServerStaysUp) {
  auto server = testing::StartServer(TestOptions());
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  server->service().SetRunHookForTesting([](const std::string& run_id) {
    if (run_id == "r000002") throw std::bad_alloc();
  });
  v1::SweepRequest request;
  for (int i = 0; i < 4; ++i) *request.add_runs() = SweepRunOf(i, "a", ShortMimo2(0.1, 50));
  const SweepResult failed = Sweep(*stub, request);
  EXPECT_EQ(failed.status.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_THAT(failed.status.error_message(), HasSubstr("run r000002 failed inside the server"));
  EXPECT_TRUE(server->service().WaitIdle(std::chrono::steady_clock::now() + std::chrono::seconds(10)));
  EXPECT_EQ(server->service().pool().pending(), 0);
  const SweepResult next = Sweep(*stub, request);
  EXPECT_TRUE(next.status.ok()) << next.status.error_message();
  EXPECT_EQ(next.responses.size(), 4u);
}

// Shutdown (the grace period over: CancelAll) mid-sweep: the runs not started are not, and
// every run that started is answered (finished points are not lost); the call ends UNAVAILABLE.
TEST(SweepTest, ShutdownDeliversEveryRunThatStarted) {
  auto server = testing::StartServer(TestOptions());
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  std::atomic<int> started{0};
  server->service().SetRunHookForTesting([&](const std::string&) { ++started; });
  v1::SweepRequest request;
  for (int i = 0; i < 40; ++i) *request.add_runs() = SweepRunOf(i, "a", ShortMimo2(0.2, 50));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto reader = stub->Sweep(&context, request);
  std::vector<v1::SweepResponse> responses(1);
  ASSERT_TRUE(reader->Read(&responses[0]));  // the sweep is running
  server->service().CancelAll();
  v1::SweepResponse r;
  while (reader->Read(&r)) responses.push_back(r);
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(static_cast<int>(responses.size()), started.load());
  EXPECT_LT(responses.size(), 40u);
  std::set<std::int64_t> points;
  for (const v1::SweepResponse& response : responses) {
    EXPECT_TRUE(points.insert(response.point()).second) << response.point();
    EXPECT_TRUE(response.has_summary());
  }
  EXPECT_EQ(responses[0].summary().reason(), v1::END_REASON_COMPLETED);
}

// paper-arm3 for `duration` s at its dt of 1e-5 (100,000 steps per second), its first
// actuator's rho `rho0`: "q42" names no variable, which only building the run finds.
v1::SimulateRequest Arm3WithRho(double duration, const std::string& rho0) {
  v1::SimulateRequest r = ShortArm3(duration);
  for (int i = 0; i < 3; ++i) {
    r.mutable_faults()->add_actuators()->add_segments()->set_rho(i == 0 ? rho0 : "1");
  }
  return r;
}

// A Sweep's cost is bounded per call (unbounded, 1,024 runs of 3,600 s would mean hours of
// pre-run validation before the first result): its runs' steps are bounded in total, checked
// with the cheap checks, before any run is built or checked.
TEST(SweepTest, TheCallsTotalStepsAreBoundedBeforeAnyRunIsValidated) {
  ServerOptions o = TestOptions();
  o.max_sweep_steps = 50'000;
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  std::atomic<int> validated{0};
  server->service().SetValidationHookForTesting([&](const std::string&) { ++validated; });
  v1::SweepRequest request;
  *request.add_runs() = SweepRunOf(0, "a", Arm3WithRho(0.2, "q42"));  // unbuildable
  *request.add_runs() = SweepRunOf(1, "a", Arm3WithRho(0.2, "1"));
  *request.add_runs() = SweepRunOf(2, "a", Arm3WithRho(0.1, "1"));  // 50,000 in all: fits
  *request.add_runs() = SweepRunOf(3, "a", Arm3WithRho(0.001, "1"));  // 100 more
  const SweepResult refused = Sweep(*stub, request);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(refused.status.error_message(),
            "runs: the physics steps of a Sweep's runs (duration / dt each) must total <= 50000 "
            "(server limit --max-sweep-steps), got 50100 by runs[3] (4 runs)");
  EXPECT_TRUE(refused.responses.empty());
  EXPECT_EQ(validated.load(), 0);  // nothing was built: runs[0]'s error was not reached

  // Within the bound, the same runs are validated, and runs[0]'s error is found.
  request.mutable_runs()->RemoveLast();
  const SweepResult invalid = Sweep(*stub, request);
  EXPECT_EQ(invalid.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(invalid.status.error_message(),
              HasSubstr("runs[0].request.faults.actuators[0].segments[0].rho"));
  EXPECT_EQ(validated.load(), 1);
}

// Validation must not hold the call's admission window (nine large Sweeps would keep ordinary
// calls refused while they validate): nothing is admitted while a sweep validates. With the
// only worker and no queue, an ordinary Simulate runs while the sweep is held inside its
// validation, and the sweep's runs are admitted afterwards.
TEST(SweepTest, OrdinaryCallsAreAdmittedWhileASweepValidates) {
  ServerOptions o = TestOptions();
  o.workers = 1;
  o.max_queue = 0;
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  std::latch validating(1), release(1);
  server->service().SetValidationHookForTesting([&](const std::string& run) {
    if (run != "runs[1]") return;
    validating.count_down();
    release.wait();
  });
  v1::SweepRequest request;
  for (int i = 0; i < 3; ++i) *request.add_runs() = SweepRunOf(i, "a", ShortMimo2(0.1, 50));
  auto sweep = std::async(std::launch::async, [&] { return Sweep(*stub, request); });
  validating.wait();  // the sweep is inside its validation, runs[0] already validated
  EXPECT_EQ(server->service().pool().pending(), 0);
  const testing::SimulateResult ordinary = testing::Simulate(*stub, ShortArm3(0.05));
  EXPECT_TRUE(ordinary.status.ok()) << ordinary.status.error_message();
  EXPECT_EQ(ordinary.run.summary.reason(), v1::END_REASON_COMPLETED);
  release.count_down();
  const SweepResult got = sweep.get();
  EXPECT_TRUE(got.status.ok()) << got.status.error_message();
  EXPECT_EQ(got.responses.size(), 3u);
}

}  // namespace
}  // namespace armbench::server
