// Hostile URDFs through every call of a running server (the URDF side of the request
// itself: tests/config/urdf_models_test.cc).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "tests/server/test_server.h"

namespace armbench::server {
namespace {

using ::testing::HasSubstr;

// ---- Hostile URDFs through every call ---------------------------------------------------------
//
// Unchecked, they cost a server dearly: 40,000 levels of nesting (280 KB) overflow TinyXML's
// stack, the loop a→b, b→c, c→b grows memory without bound, and 60,000 attributes on one element
// cost minutes of CPU; a call that parsed before admission let them reach even a busy server.
// Now the pre-scan refuses the first and the third, the loop check the second, each after
// admission: the calls end with the refusal, the server's memory stays where it was, and the
// server serves the next call.

std::string Nested40000() {
  std::string text = "<robot name=\"r\">";
  for (int i = 0; i < 40'000; ++i) text += "<a>";
  for (int i = 0; i < 40'000; ++i) text += "</a>";
  return text + "</robot>";
}

std::string Loop() {
  const std::string inertial =
      "<inertial><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" "
      "izz=\"0.1\"/></inertial>";
  const auto joint = [](const std::string& name, const std::string& parent,
                        const std::string& child) {
    return absl::StrCat("<joint name=\"", name, "\" type=\"revolute\"><parent link=\"", parent,
                        "\"/><child link=\"", child,
                        "\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" "
                        "velocity=\"1\"/></joint>");
  };
  return absl::StrCat("<robot name=\"loop\"><link name=\"a\"/><link name=\"b\">", inertial,
                      "</link><link name=\"c\">", inertial, "</link>", joint("ab", "a", "b"),
                      joint("bc", "b", "c"), joint("cb", "c", "b"), "</robot>");
}

std::string Attributes60000() {
  std::string text = "<robot name=\"r\"><link name=\"a\"";
  for (int i = 0; i < 60'000; ++i) absl::StrAppend(&text, " a", i, "=\"\"");
  return text + "/></robot>";
}

struct Hostile {
  std::string name;
  std::string urdf;
  std::string refusal;  // after "scene.arm."
};
std::vector<Hostile> HostileUrdfs() {
  return {{"nested", Nested40000(), "urdf: line 1: elements nested deeper than 64 levels"},
          {"loop", Loop(), "urdf: kinematic loop through link \"b\""},
          {"attributes", Attributes60000(),
           "urdf: line 1: an element with more than 32 attributes"}};
}

// This process's resident memory [MiB].
double ResidentMib() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmRSS:") {
      double kib = 0;
      status >> kib;
      return kib / 1024.0;
    }
  }
  return 0;
}

// Each call gets a deadline: a regression hangs no test.
void SetDeadline(grpc::ClientContext* context) {
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
}

v1::SimulateRequest SimulateUrdf(const std::string& urdf) {
  v1::SimulateRequest r;
  r.set_preset("panda7-faults");
  r.mutable_scene()->mutable_arm()->set_urdf(urdf);
  r.mutable_options()->set_duration(0.01);
  r.set_summary_only(true);
  return r;
}

grpc::Status SimulateStatus(v1::ArmBench::Stub& stub, const v1::SimulateRequest& request) {
  grpc::ClientContext context;
  SetDeadline(&context);
  return testing::Simulate(stub, request, &context).status;
}

grpc::Status ControlStatus(v1::ArmBench::Stub& stub, const std::string& urdf) {
  grpc::ClientContext context;
  SetDeadline(&context);
  auto stream = stub.Control(&context);
  v1::ControlRequest first;
  first.mutable_start()->set_preset("panda7-faults");
  first.mutable_start()->mutable_scene()->mutable_arm()->set_urdf(urdf);
  first.mutable_start()->mutable_options()->set_duration(0.01);
  stream->Write(first);
  stream->WritesDone();
  v1::ControlResponse response;
  while (stream->Read(&response)) {
  }
  return stream->Finish();
}

// A Compare of `runs` runs (pd, then proposed).
grpc::Status CompareStatus(v1::ArmBench::Stub& stub, const std::string& urdf, int runs) {
  v1::CompareRequest r;
  r.set_preset("panda7-faults");
  r.mutable_scene()->mutable_arm()->set_urdf(urdf);
  r.mutable_options()->set_duration(0.01);
  r.set_summary_only(true);
  r.add_runs()->mutable_controller()->mutable_pd();
  if (runs > 1) r.add_runs()->mutable_controller()->mutable_proposed();
  grpc::ClientContext context;
  SetDeadline(&context);
  auto reader = stub.Compare(&context, r);
  v1::CompareResponse response;
  while (reader->Read(&response)) {
  }
  return reader->Finish();
}

grpc::Status SweepStatus(v1::ArmBench::Stub& stub, const std::string& urdf) {
  v1::SweepRequest r;
  for (int i = 0; i < 3; ++i) {
    v1::SweepRun* run = r.add_runs();
    run->set_point(i);
    *run->mutable_request() = SimulateUrdf(urdf);
  }
  grpc::ClientContext context;
  SetDeadline(&context);
  auto reader = stub.Sweep(&context, r);
  v1::SweepResponse response;
  while (reader->Read(&response)) {
  }
  return reader->Finish();
}

grpc::Status StabilityStatus(v1::ArmBench::Stub& stub, const std::string& urdf) {
  v1::StabilityRequest r;
  r.set_preset("panda7-faults");
  r.mutable_scene()->mutable_arm()->set_urdf(urdf);
  r.mutable_options()->set_duration(0.01);
  r.add_runs()->mutable_controller()->mutable_pd();
  r.set_skip_control_period(true);
  grpc::ClientContext context;
  SetDeadline(&context);
  v1::StabilityResponse response;
  return stub.Stability(&context, r, &response);
}

class UrdfIntakeTest : public ::testing::Test {
 protected:
  void Start(int workers, int max_queue) {
    ServerOptions options = testing::TestOptions();
    options.workers = workers;
    options.max_queue = max_queue;
    server_ = testing::StartServer(options);
    ASSERT_NE(server_, nullptr);
    stub_ = testing::InProcessStub(*server_);
  }
  // The server still serves an ordinary call.
  void ExpectServing() {
    EXPECT_TRUE(server_->service().WaitIdle(std::chrono::steady_clock::now() +
                                            std::chrono::seconds(30)));
    const grpc::Status s = SimulateStatus(*stub_, testing::ShortArm3(0.01));
    EXPECT_TRUE(s.ok()) << s.error_message();
  }
  std::unique_ptr<Server> server_;
  std::unique_ptr<v1::ArmBench::Stub> stub_;
};

TEST_F(UrdfIntakeTest, EveryCallRefusesTheHostileUrdfsNamingTheBoundWithItsMemoryBounded) {
  Start(2, 2);
  for (const Hostile& h : HostileUrdfs()) {
    const std::string refusal = "scene.arm." + h.refusal;
    const double before = ResidentMib();
    const auto expect = [&](const grpc::Status& s, const std::string& call,
                            const std::string& prefix = "") {
      EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << h.name << " " << call;
      EXPECT_EQ(s.error_message(), prefix + refusal) << h.name << " " << call;
    };
    expect(SimulateStatus(*stub_, SimulateUrdf(h.urdf)), "Simulate");
    expect(ControlStatus(*stub_, h.urdf), "Control");
    expect(CompareStatus(*stub_, h.urdf, 2), "Compare");
    expect(SweepStatus(*stub_, h.urdf), "Sweep", "runs[0].request.");
    expect(StabilityStatus(*stub_, h.urdf), "Stability");
    // An unchecked loop's walk grows by ~100 MB/s; a parse leaves a few MB at most.
    EXPECT_LT(ResidentMib() - before, 64.0) << h.name;
    ExpectServing();
  }
}

// The URDF is parsed only after admission: a busy server refuses the call at once ("server busy"),
// whatever the text, Control included (parsed before admission, a deeply nested URDF crashed a
// busy server through it).
TEST_F(UrdfIntakeTest, ABusyServerRefusesEveryCallBeforeParsingItsUrdf) {
  Start(1, 0);
  std::atomic<bool> occupied{false};
  std::promise<void> started, release;
  std::shared_future<void> released = release.get_future().share();
  server_->service().SetRunHookForTesting([&, released](const std::string&) {
    if (occupied.exchange(true)) return;
    started.set_value();
    released.wait();  // the only worker stays taken until the test is done
  });
  std::thread occupant([&] { SimulateStatus(*stub_, testing::ShortArm3(0.01)); });
  started.get_future().wait();
  for (const Hostile& h : HostileUrdfs()) {
    const double before = ResidentMib();
    for (const auto& [call, status] : std::vector<std::pair<std::string, grpc::Status>>{
             {"Simulate", SimulateStatus(*stub_, SimulateUrdf(h.urdf))},
             {"Control", ControlStatus(*stub_, h.urdf)},
             {"Compare", CompareStatus(*stub_, h.urdf, 1)},  // one run fits the server
             {"Sweep", SweepStatus(*stub_, h.urdf)},
             {"Stability", StabilityStatus(*stub_, h.urdf)}}) {
      EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << h.name << " " << call;
      EXPECT_THAT(status.error_message(), HasSubstr("server busy")) << h.name << " " << call;
    }
    EXPECT_LT(ResidentMib() - before, 64.0) << h.name;
  }
  release.set_value();
  occupant.join();
  ExpectServing();
}

}  // namespace
}  // namespace armbench::server
