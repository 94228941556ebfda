// The Stability RPC through a real in-process server: its answer, its field-named errors, and
// admission on the worker pool.
#include "server/stability_call.h"

#include <gtest/gtest.h>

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
}

TEST(StabilityCall, MoreStudiesThanThePoolAdmitsAreRefusedAtOnce) {
  ServerOptions options = TestOptions();
  options.workers = 1;
  options.max_queue = 0;
  auto server = StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = InProcessStub(*server);
  grpc::ClientContext context;
  v1::StabilityResponse response;
  // Two studies (dt and control period) for one worker and no queue.
  const grpc::Status status = stub->Stability(&context, ShortStudy(), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
}

}  // namespace
}  // namespace armbench::server
