// The Stability RPC through a real in-process server: its answer, its field-named errors, and
// admission on the worker pool, the request bounds, and a throw inside a study.
#include "server/stability_call.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <future>
#include <latch>
#include <new>

#include "absl/strings/str_cat.h"
#include "base/check.h"

#include "tests/server/test_server.h"

namespace armbench::server {
namespace {

using testing::InProcessStub;
using testing::StartServer;
using testing::TestOptions;

v1::StabilityRequest ShortStudy() {
  v1::StabilityRequest r;
  r.set_preset("paper-arm3");
  r.mutable_options()->set_duration(0.2);
  r.add_runs()->mutable_controller()->mutable_proposed_known();
  r.mutable_dt()->set_low(1e-5);
  r.mutable_dt()->set_high(4e-5);
  r.mutable_control_period()->set_high(4e-5);
  return r;
}

TEST(StabilityCall, AnswersEveryStudyOfEveryRun) {
  auto server = StartServer(TestOptions());
  ASSERT_NE(server, nullptr);
  auto stub = InProcessStub(*server);
  grpc::ClientContext context;
  v1::StabilityResponse response;
  const grpc::Status status = stub->Stability(&context, ShortStudy(), &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(response.results_size(), 1);
  const v1::StabilityResult& r = response.results(0);
  EXPECT_EQ(r.label(), "proposed_known");
  EXPECT_EQ(response.metric(), "max_abs_e_tail");
  EXPECT_EQ(r.dt().variable(), "dt");
  EXPECT_EQ(r.control_period().variable(), "control_period");
  // The known-direction law passes its whole (small) brackets.
  EXPECT_DOUBLE_EQ(r.dt().largest_passing(), 4e-5);
  EXPECT_FALSE(r.dt().has_smallest_failing());
  ASSERT_EQ(r.dt().points_size(), 2);
  EXPECT_TRUE(r.dt().points(0).passes());
  EXPECT_EQ(r.dt().points(0).reason(), v1::END_REASON_COMPLETED);
  EXPECT_TRUE(r.dt().has_reference_metric());
  EXPECT_NEAR(r.control_period().largest_passing(), 4e-5, 1e-15);
  // The default tolerance is relative, 10% of the reference's metric; the metric's unit is the
  // arm's (its RunHeader's).
  EXPECT_TRUE(response.relative_tolerance());
  EXPECT_DOUBLE_EQ(response.tolerance(), 0.1);
  EXPECT_EQ(response.metric_unit(), "rad");
  for (const v1::StabilityStudy* study : {&r.dt(), &r.control_period()}) {
    for (const v1::StabilityPoint& p : study->points()) {
      EXPECT_EQ(p.passes(), p.reason() == v1::END_REASON_COMPLETED && p.has_metric() &&
                                std::abs(p.metric() - study->reference_metric()) <=
                                    0.1 * std::abs(study->reference_metric()))
          << p.value();
    }
  }
}

// An absolute tolerance is the metric's unit: 1 rad passes whatever the tail error does, a
// relative one of 1e-9 only the reference itself.
TEST(StabilityCall, ATolerancePassesByItsKind) {
  auto server = StartServer(TestOptions());
  ASSERT_NE(server, nullptr);
  auto stub = InProcessStub(*server);
  const auto call = [&](const v1::StabilityRequest& request) {
    grpc::ClientContext context;
    v1::StabilityResponse response;
    const grpc::Status status = stub->Stability(&context, request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response;
  };
  v1::StabilityRequest absolute = ShortStudy();
  absolute.set_skip_control_period(true);
  absolute.set_tolerance(1.0);
  const v1::StabilityResponse loose = call(absolute);
  EXPECT_FALSE(loose.relative_tolerance());
  ASSERT_EQ(loose.results_size(), 1);
  EXPECT_DOUBLE_EQ(loose.results(0).dt().largest_passing(), 4e-5);
  v1::StabilityRequest relative = ShortStudy();
  relative.set_skip_control_period(true);
  relative.set_relative_tolerance(1e-9);
  const v1::StabilityResponse tight = call(relative);
  EXPECT_TRUE(tight.relative_tolerance());
  ASSERT_EQ(tight.results_size(), 1);
  ASSERT_GE(tight.results(0).dt().points_size(), 2);
  EXPECT_TRUE(tight.results(0).dt().points(0).passes()) << "the reference";
  EXPECT_FALSE(tight.results(0).dt().points(1).passes()) << "dt = 4e-5 is not bit for bit 1e-5";
}

TEST(StabilityCall, BadRequestsNameTheField) {
  auto server = StartServer(TestOptions());
  ASSERT_NE(server, nullptr);
  auto stub = InProcessStub(*server);
  const auto call = [&](const v1::StabilityRequest& request) {
    grpc::ClientContext context;
    v1::StabilityResponse response;
    return stub->Stability(&context, request, &response);
  };
  v1::StabilityRequest none = ShortStudy();
  none.clear_runs();
  EXPECT_EQ(call(none).error_message(), "runs: must have >= 1 run, got 0");
  v1::StabilityRequest inverted = ShortStudy();
  inverted.mutable_dt()->set_high(1e-6);
  const grpc::Status bad = call(inverted);
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad.error_message(), "dt.high: must be > low = 1e-05 and finite, got 1e-06");
  v1::StabilityRequest gain = ShortStudy();
  gain.mutable_runs(0)->mutable_controller()->mutable_proposed_known()->set_k(-1);
  EXPECT_EQ(call(gain).error_message(), "runs[0].controller.proposed_known.k: must be > 0, got -1");
  v1::StabilityRequest tolerance = ShortStudy();
  tolerance.set_tolerance(0);
  EXPECT_EQ(call(tolerance).error_message(), "tolerance: must be > 0 and finite, got 0");
  v1::StabilityRequest relative = ShortStudy();
  relative.set_relative_tolerance(-0.1);
  EXPECT_EQ(call(relative).error_message(), "relative_tolerance: must be > 0 and finite, got -0.1");
  relative.set_tolerance(1e-3);
  EXPECT_EQ(call(relative).error_message(),
            "relative_tolerance: give tolerance (absolute) or relative_tolerance, not both");
}

// A study of more pieces than the pool admits at once must not be refused forever (Stability
// with 10–16 controllers needs more turns than an idle default server has): its studies run
// through a window of --workers slots in turn, so two studies (dt and control period) on one
// worker and no queue complete; only a server with no free slot refuses, at once (retrying helps
// then).
TEST(StabilityCall, AStudyLargerThanThePoolRunsThroughItInTurnAndABusyPoolRefusesAtOnce) {
  ServerOptions options = TestOptions();
  options.workers = 1;
  options.max_queue = 0;
  auto server = StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = InProcessStub(*server);
  {
    grpc::ClientContext context;
    v1::StabilityResponse response;
    const grpc::Status status = stub->Stability(&context, ShortStudy(), &response);
    ASSERT_TRUE(status.ok()) << status.error_message();
    ASSERT_EQ(response.results_size(), 1);
    EXPECT_EQ(response.results(0).dt().points_size(), 2);
    EXPECT_GT(response.results(0).control_period().points_size(), 0);
  }
  // A run holds the only worker: the study is refused at once.
  std::latch started(1), release(1);
  server->service().SetRunHookForTesting([&](const std::string&) {
    started.count_down();
    release.wait();
  });
  auto busy = std::async(std::launch::async,
                         [&] { return testing::Simulate(*stub, testing::ShortArm3(0.01)); });
  started.wait();
  grpc::ClientContext context;
  v1::StabilityResponse response;
  const grpc::Status status = stub->Stability(&context, ShortStudy(), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
  EXPECT_THAT(status.error_message(), ::testing::HasSubstr("server busy"));
  release.count_down();
  EXPECT_TRUE(busy.get().status.ok());
}

// At the bound: 16 controllers (32 studies) on an idle server of 2 workers and a queue
// of 2 (short horizons), each study answered.
TEST(StabilityCall, SixteenControllersCompleteOnAnIdleTwoWorkerServer) {
  auto server = StartServer(TestOptions());  // 2 workers, queue 2, --max-compare-runs 16
  ASSERT_NE(server, nullptr);
  auto stub = InProcessStub(*server);
  v1::StabilityRequest request = ShortStudy();
  request.mutable_options()->set_duration(0.01);
  request.clear_runs();
  for (int i = 0; i < 16; ++i) {
    v1::ComparedRun* run = request.add_runs();
    run->set_label(absl::StrCat("pd", i));
    run->mutable_controller()->mutable_pd()->set_kp(100.0 + 10.0 * i);
  }
  grpc::ClientContext context;
  v1::StabilityResponse response;
  const grpc::Status status = stub->Stability(&context, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(response.results_size(), 16);
  for (int i = 0; i < 16; ++i) {
    const v1::StabilityResult& r = response.results(i);
    EXPECT_EQ(r.label(), absl::StrCat("pd", i));
    EXPECT_GT(r.dt().points_size(), 0) << r.label();
    EXPECT_GT(r.control_period().points_size(), 0) << r.label();
  }
  EXPECT_EQ(server->service().pool().pending(), 0);
}

// The step count that breaks --max-steps with the digits that show it (six digits would print
// 10000000.5 as "1e+07", alike the bound 10000000).
TEST(StabilityCall, TheStepBoundSaysTheStepsItGot) {
  auto server = StartServer(TestOptions());  // --max-steps 1e7
  ASSERT_NE(server, nullptr);
  auto stub = InProcessStub(*server);
  v1::StabilityRequest request = ShortStudy();
  request.mutable_options()->set_duration(0.2);
  request.mutable_dt()->set_low(0.2 / 10'000'000.5);
  grpc::ClientContext context;
  v1::StabilityResponse response;
  const grpc::Status status = stub->Stability(&context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
  EXPECT_EQ(status.error_message(),
            absl::StrCat("dt.low: duration / dt.low must be <= 10000000 steps (server limit "
                         "--max-steps), got ",
                         base::Shortest(0.2 / (0.2 / 10'000'000.5))));
  EXPECT_THAT(status.error_message(), ::testing::HasSubstr("got 10000000.5"));
}

// Sizes before anything is parsed, costs before admission: `set` entries, runs, the duration.
TEST(StabilityCall, OversizedAndCostlyRequestsAreRefusedNamingTheBound) {
  ServerOptions options = TestOptions();
  options.max_compare_runs = 2;
  auto server = StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = InProcessStub(*server);
  const auto call = [&](const v1::StabilityRequest& request) {
    grpc::ClientContext context;
    v1::StabilityResponse response;
    return stub->Stability(&context, request, &response);
  };
  v1::StabilityRequest sets = ShortStudy();
  for (int i = 0; i < 65; ++i) sets.add_set("options.duration=0.2");
  grpc::Status s = call(sets);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(s.error_message(), "set: must have <= 64 entries (server limit), got 65");

  v1::StabilityRequest runs = ShortStudy();
  for (int i = 0; i < 2; ++i) runs.add_runs()->mutable_controller()->mutable_pd();
  s = call(runs);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(s.error_message(), "runs: must have <= 2 entries (server limit --max-compare-runs), got 3");

  v1::StabilityRequest long_study = ShortStudy();
  long_study.add_set("options.duration=100");  // over --max-duration 60, once applied
  s = call(long_study);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(s.error_message(), ::testing::HasSubstr("options.duration: must be <= 60 s"));
}

// A throw inside a study (standing for bad_alloc) ends the call INTERNAL naming the study, every
// study's worker is free again, and the server goes on serving.
TEST(StabilityCall, AThrowInsideAStudyEndsTheCallInternalAndTheServerStaysUp) {
  auto server = StartServer(TestOptions());
  ASSERT_NE(server, nullptr);
  auto stub = InProcessStub(*server);
  server->service().SetRunHookForTesting([](const std::string& name) {
    if (name == "proposed_known control_period") throw std::bad_alloc();
  });
  grpc::ClientContext context;
  v1::StabilityResponse response;
  const grpc::Status failed = stub->Stability(&context, ShortStudy(), &response);
  EXPECT_EQ(failed.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_THAT(failed.error_message(),
              ::testing::HasSubstr("run proposed_known control_period failed inside the server"));
  EXPECT_EQ(server->service().pool().pending(), 0);
  v1::StabilityRequest dt_only = ShortStudy();
  dt_only.set_skip_control_period(true);
  grpc::ClientContext next_context;
  v1::StabilityResponse next;
  const grpc::Status ok = stub->Stability(&next_context, dt_only, &next);
  EXPECT_TRUE(ok.ok()) << ok.error_message();
  EXPECT_EQ(next.results_size(), 1);
}

}  // namespace
}  // namespace armbench::server
