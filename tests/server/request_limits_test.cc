// The request's size bounds (every repeated field, the texts) and a run's cost bounds, each
// refused with RESOURCE_EXHAUSTED naming the field and the bound.

#include "server/request_limits.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "armbench/v1/armbench.pb.h"
#include "scenarios/presets.h"

namespace armbench::server {
namespace {

using ::testing::HasSubstr;

v1::SimulateRequest WithSegments(int per_actuator, int actuators = 1) {
  v1::SimulateRequest r;
  r.set_preset("paper-arm3");
  for (int a = 0; a < actuators; ++a) {
    auto* actuator = r.mutable_faults()->add_actuators();
    for (int i = 0; i < per_actuator; ++i) {
      auto* s = actuator->add_segments();
      s->set_t_start(i);
      s->set_t_end(i + 1);
      s->set_rho("0.5");
    }
  }
  return r;
}

std::string Message(const absl::Status& s) { return std::string(s.message()); }

TEST(RequestLimitsTest, TheIssuesHundredThousandSegmentsAreRefusedByCount) {
  const absl::Status s = CheckRequestSize(WithSegments(100000), RequestLimits{});
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(Message(s),
            "faults.actuators[0].segments: must have <= 256 entries (server limit), got 100000");
}

TEST(RequestLimitsTest, SegmentsAreBoundedPerActuatorAndInTotal) {
  EXPECT_TRUE(CheckRequestSize(WithSegments(256), RequestLimits{}).ok());
  const absl::Status total = CheckRequestSize(WithSegments(256, 5), RequestLimits{});
  EXPECT_EQ(total.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(Message(total), HasSubstr("faults.actuators[4].segments: the request's fault "
                                        "segments must total <= 1024 (server limit)"));
}

TEST(RequestLimitsTest, EveryOtherListIsBoundedByTheJointLimit) {
  ServerOptions options;
  options.max_joints = 8;
  const RequestLimits limits = RequestLimits::FromOptions(options);
  v1::SimulateRequest r;
  for (int i = 0; i < 9; ++i) r.mutable_scene()->add_q0(0.0);
  EXPECT_EQ(Message(CheckRequestSize(r, limits)),
            "scene.q0: must have <= 8 entries (server limit), got 9");
  r.mutable_scene()->clear_q0();
  for (int i = 0; i < 9; ++i) r.mutable_reference()->add_positions("t");
  EXPECT_THAT(Message(CheckRequestSize(r, limits)), HasSubstr("reference.positions: must have <= 8"));
  r.mutable_reference()->clear_positions();
  for (int i = 0; i < 9; ++i) r.mutable_scene()->mutable_arm()->add_links();
  EXPECT_THAT(Message(CheckRequestSize(r, limits)), HasSubstr("scene.arm.links: must have <= 8"));
  r.mutable_scene()->mutable_arm()->clear_links();
  for (int i = 0; i < 9; ++i) r.mutable_faults()->add_disturbances("0");
  EXPECT_THAT(Message(CheckRequestSize(r, limits)),
              HasSubstr("faults.disturbances: must have <= 8"));
}

TEST(RequestLimitsTest, CompareRunsAndLabelsAreBounded) {
  v1::CompareRequest r;
  for (int i = 0; i < 17; ++i) r.add_runs()->mutable_controller()->mutable_pd();
  EXPECT_EQ(Message(CheckRequestSize(r, RequestLimits{})),
            "runs: must have <= 16 entries (server limit --max-compare-runs), got 17");
  r.mutable_runs()->RemoveLast();
  r.mutable_runs(3)->set_label(std::string(1 << 20, 'x'));  // a 1 MB label
  EXPECT_EQ(Message(CheckRequestSize(r, RequestLimits{})),
            "runs[3].label: must be <= 256 bytes (server limit), got 1048576");
}

TEST(RequestLimitsTest, TheRequestsTextsAreBoundedInTotal) {
  v1::SimulateRequest r = WithSegments(40);
  for (auto& s : *r.mutable_faults()->mutable_actuators(0)->mutable_segments()) {
    s.set_rho(std::string(4000, '1'));  // each within the 4096-byte expression bound
  }
  const absl::Status s = CheckRequestSize(r, RequestLimits{});
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(Message(s), HasSubstr("faults.actuators[0].segments[16].rho: the request's "
                                    "expressions and texts must total <= 65536 bytes"));
}

// The newer calls' lists: `set` entries (of any request), a Sweep's runs (its own flag), and
// each Sweep run bounded as a request of its own under its path.
TEST(RequestLimitsTest, SetEntriesAndSweepRunsAreBounded) {
  v1::SimulateRequest r;
  for (int i = 0; i < 65; ++i) r.add_set("options.duration=0.1");
  EXPECT_EQ(Message(CheckRequestSize(r, RequestLimits{})),
            "set: must have <= 64 entries (server limit), got 65");
  v1::ControlStart start;
  for (int i = 0; i < 65; ++i) start.add_set("options.duration=0.1");
  EXPECT_EQ(CheckRequestSize(start, RequestLimits{}).code(), absl::StatusCode::kResourceExhausted);

  ServerOptions options;
  options.max_sweep_runs = 3;
  const RequestLimits limits = RequestLimits::FromOptions(options);
  v1::SweepRequest sweep;
  for (int i = 0; i < 4; ++i) sweep.add_runs();
  EXPECT_EQ(Message(CheckRequestSize(sweep, limits)),
            "runs: must have <= 3 entries (server limit --max-sweep-runs), got 4");
  v1::SweepRun run;
  *run.mutable_request() = WithSegments(257);
  EXPECT_EQ(Message(CheckRequestSize(run, limits, "runs[2].")),
            "runs[2].request.faults.actuators[0].segments: must have <= 256 entries (server "
            "limit), got 257");
  run.Clear();
  run.set_key(std::string(300, 'k'));
  EXPECT_EQ(Message(CheckRequestSize(run, limits, "runs[0].")),
            "runs[0].key: must be <= 256 bytes (server limit), got 300");
}

// A URDF is a whole model: bounded on its own (1 MiB, as scenes/urdf_arm.h), not by the
// per-expression bound nor counted in the request's text total.
TEST(RequestLimitsTest, AUrdfIsBoundedOnItsOwn) {
  const RequestLimits limits = RequestLimits::FromOptions(ServerOptions{});
  v1::SimulateRequest r;
  r.mutable_scene()->mutable_arm()->set_urdf(std::string(200 << 10, ' '));
  EXPECT_TRUE(CheckRequestSize(r, limits).ok());
  r.mutable_scene()->mutable_arm()->set_urdf(std::string((1 << 20) + 1, ' '));
  EXPECT_EQ(Message(CheckRequestSize(r, limits)),
            "scene.arm.urdf: must be <= 1048576 bytes (server limit), got 1048577");
}

scenarios::Scenario Arm3() { return *scenarios::FindPreset("paper-arm3"); }

TEST(RequestLimitsTest, StepCountsBeyondMaxStepsAreResourceExhaustedNamingTheFlag) {
  ServerOptions options;
  options.max_steps = 1'000'000;
  scenarios::Scenario s = Arm3();
  s.options.duration = 20;
  s.options.dt = 1e-5;  // 2,000,000 steps
  absl::Status st = CheckRunCost(s, options);
  EXPECT_EQ(st.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(Message(st), HasSubstr("options.dt: duration / dt must be <= 1000000 steps (server "
                                     "limit --max-steps), got 1999999.9999999998 "));
  // The smallest double: duration / dt is inf, which was let through to the library's cap.
  s.options.dt = 5e-324;
  st = CheckRunCost(s, options);
  EXPECT_EQ(st.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(Message(st), HasSubstr("got inf (duration 20 s, dt 5e-324 s)"));
}

TEST(RequestLimitsTest, AControlPeriodBeyondInt64StepsIsRefusedNotCast) {
  ServerOptions options;
  scenarios::Scenario s = Arm3();
  s.options.dt = 1e-5;
  s.options.control_period = 1e14;  // 1e19 steps of dt: beyond int64 (9.2e18)
  const absl::Status st = CheckRunCost(s, options);
  EXPECT_EQ(st.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(Message(st),
            "options.control_period: control_period / dt must be <= 1000000000 steps (server "
            "limit --max-steps), got 1e+19");
}

TEST(RequestLimitsTest, DurationAndLinksAreBoundedByTheirFlags) {
  ServerOptions options;
  options.max_duration = 10;
  scenarios::Scenario s = Arm3();
  s.options.duration = 10.5;
  EXPECT_EQ(Message(CheckRunCost(s, options)),
            "options.duration: must be <= 10 s (server limit --max-duration), got 10.5");
  s.options.duration = 1;
  options.max_joints = 2;
  EXPECT_THAT(Message(CheckRunCost(s, options)),
              HasSubstr("scene.arm.links: must have <= 2 links (server limit --max-joints), got 3"));
  EXPECT_TRUE(CheckRunCost(Arm3(), ServerOptions{}).ok());
}

TEST(RequestLimitsTest, StageFaultListsAreBoundedAndADelaysBufferBeforeTheRunIsBuilt) {
  v1::SimulateRequest r;
  for (int i = 0; i < 257; ++i) r.mutable_faults()->add_sensor_faults()->set_joint(1);
  EXPECT_EQ(Message(CheckRequestSize(r, RequestLimits{})),
            "faults.sensor_faults: must have <= 256 entries (server limit), got 257");
  r.mutable_faults()->mutable_sensor_faults()->RemoveLast();
  EXPECT_TRUE(CheckRequestSize(r, RequestLimits{}).ok());

  scenarios::Scenario s = Arm3();
  s.options.dt = 1e-5;
  s.faults.actuator_faults = {
      {"delay", 1, scenes::SensedSignal::kQ, 0, scenes::kForever, {20.0}}};  // 2e6 steps
  const absl::Status st = CheckRunCost(s, ServerOptions{});
  EXPECT_EQ(st.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(Message(st),
            "faults.actuator_faults[0].delay.tau: tau / dt must be <= 1048576 steps (its buffer), "
            "got 1999999.9999999998");
  s.faults.actuator_faults[0].params[0] = 1e-3;
  EXPECT_TRUE(CheckRunCost(s, ServerOptions{}).ok());
}

}  // namespace
}  // namespace armbench::server
