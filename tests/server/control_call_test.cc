// Service::Control against a real server (in-process channel): a law in the client is run and
// measured exactly like a built-in one; bad answers, silence and bad starts are refused cleanly.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <new>
#include <optional>
#include <string>
#include <thread>

#include "tests/server/test_server.h"

namespace armbench::server {
namespace {

using ::testing::HasSubstr;
using testing::CollectedRun;

constexpr double kKp = 400, kKd = 40;  // the PD gains both sides use

// u = −Kp·e − Kd·ė, as controllers::Pd writes it.
std::vector<double> Pd(const v1::Observation& x) {
  std::vector<double> u(static_cast<std::size_t>(x.q_size()));
  for (int i = 0; i < x.q_size(); ++i) {
    u[static_cast<std::size_t>(i)] =
        -kKp * (x.q(i) - x.q_ref(i)) - kKd * (x.dq(i) - x.dq_ref(i));
  }
  return u;
}

struct ControlResult {
  grpc::Status status;
  CollectedRun run;
  std::int64_t observations{0};
};

// Drives a Control call: `law` answers each observation (nullopt: stop answering and wait for
// the server to end the call).
using Law = std::function<std::optional<std::vector<double>>(const v1::Observation&)>;
ControlResult Control(v1::ArmBench::Stub& stub, const v1::ControlStart& start, const Law& law) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto stream = stub.Control(&context);
  v1::ControlRequest first;
  *first.mutable_start() = start;
  ControlResult out;
  stream->Write(first);
  v1::ControlResponse response;
  v1::ControlRequest answer;
  bool answering = true;
  while (stream->Read(&response)) {
    if (response.has_observation()) {
      ++out.observations;
      if (!answering) continue;
      const auto u = law(response.observation());
      if (!u) {
        answering = false;
        continue;
      }
      answer.mutable_action()->mutable_u()->Assign(u->begin(), u->end());
      answer.mutable_action()->set_tick(response.observation().tick());
      stream->Write(answer);
    } else {
      out.run.AddResponse(response);
    }
  }
  stream->WritesDone();
  out.status = stream->Finish();
  return out;
}

// Drives a Control call whose client sends, for each observation, the answers `answers` gives
// (each a tick and u: the lockstep's one answer with the observation's tick, or others).
struct Answer {
  std::int64_t tick;
  std::vector<double> u;
};
using Answers = std::function<std::vector<Answer>(const v1::Observation&)>;
ControlResult ControlAnswering(v1::ArmBench::Stub& stub, const v1::ControlStart& start,
                               const Answers& answers) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto stream = stub.Control(&context);
  v1::ControlRequest first;
  *first.mutable_start() = start;
  ControlResult out;
  stream->Write(first);
  v1::ControlResponse response;
  v1::ControlRequest message;
  while (stream->Read(&response)) {
    if (!response.has_observation()) {
      out.run.AddResponse(response);
      continue;
    }
    ++out.observations;
    for (const Answer& a : answers(response.observation())) {
      message.mutable_action()->set_tick(a.tick);
      message.mutable_action()->mutable_u()->Assign(a.u.begin(), a.u.end());
      stream->Write(message);
    }
  }
  stream->WritesDone();
  out.status = stream->Finish();
  return out;
}

v1::ControlStart Arm3(double duration) {
  v1::ControlStart start;
  start.set_preset("paper-arm3");
  start.mutable_options()->set_duration(duration);
  start.set_label("test_pd");
  return start;
}

class ControlCallTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = testing::StartServer(testing::TestOptions());
    ASSERT_NE(server_, nullptr);
    stub_ = testing::InProcessStub(*server_);
  }
  std::unique_ptr<Server> server_;
  std::unique_ptr<v1::ArmBench::Stub> stub_;
};

// A PD law in the client against the built-in pd over the same request at `control_period`
// (0: every step): the same samples and metrics bit for bit.
void ExpectTheBuiltInPdsBits(v1::ArmBench::Stub& stub, double control_period,
                             std::int64_t expected_ticks) {
  v1::ControlStart start = Arm3(0.05);
  if (control_period > 0) start.mutable_options()->set_control_period(control_period);
  const ControlResult remote = Control(stub, start, Pd);
  ASSERT_TRUE(remote.status.ok()) << remote.status.error_message();
  EXPECT_EQ(remote.observations, expected_ticks);

  v1::SimulateRequest request = testing::ShortArm3(0.05);
  request.mutable_controller()->mutable_pd()->set_kp(kKp);
  request.mutable_controller()->mutable_pd()->set_kd(kKd);
  if (control_period > 0) request.mutable_options()->set_control_period(control_period);
  const testing::SimulateResult built_in = testing::Simulate(stub, request);
  ASSERT_TRUE(built_in.status.ok()) << built_in.status.error_message();

  const CollectedRun& a = remote.run;
  const CollectedRun& b = built_in.run;
  ASSERT_TRUE(a.has_header && a.has_summary && !a.message_after_summary);
  EXPECT_FALSE(a.header.scenario().has_controller());  // the client is the controller
  ASSERT_EQ(a.header.signals_size(), b.header.signals_size());
  for (int i = 0; i < a.header.signals_size(); ++i) {
    const auto column = static_cast<std::size_t>(i);
    EXPECT_EQ(a.header.signals(i).name(), b.header.signals(i).name());
    ASSERT_EQ(a.columns[column].size(), b.columns[column].size());
    EXPECT_EQ(0, std::memcmp(a.columns[column].data(), b.columns[column].data(),
                             a.columns[column].size() * sizeof(double)))
        << a.header.signals(i).name();
  }
  EXPECT_EQ(a.summary.reason(), v1::END_REASON_COMPLETED);
  EXPECT_EQ(a.summary.steps(), b.summary.steps());
  EXPECT_EQ(a.summary.metrics_size(), b.summary.metrics_size());
  for (const auto& [name, value] : b.summary.metrics()) {
    ASSERT_TRUE(a.summary.metrics().contains(name)) << name;
    EXPECT_EQ(a.summary.metrics().at(name), value) << name;
  }
}

TEST_F(ControlCallTest, APdLawInTheClientGivesTheBuiltInPdsSamplesAndMetricsBitForBit) {
  // paper-arm3 steps at 1e-5 with control every step: one observation per physics step.
  ExpectTheBuiltInPdsBits(*stub_, 0.0, 5000);
}

// The steps between two ticks are taken by the gRPC thread that got the answer when they are
// few (a lockstep, a 1 kHz law: 100 steps), by the run's worker when they are many (500 steps:
// the answer's thread takes the first stretch, the worker the rest): the same bits either way.
TEST_F(ControlCallTest, TheBitsDoNotDependOnWhichThreadTakesTheStepsBetweenTicks) {
  ExpectTheBuiltInPdsBits(*stub_, 1e-3, 50);
  ExpectTheBuiltInPdsBits(*stub_, 5e-3, 10);
}

// The batched lockstep against the plain one: a PD law of its own hold (it computes u every
// 10th tick and holds it, with a declared state: the tick it computed at) answers every tick in
// one run and, in the other, says so (hold_ticks = 9) and gets a tenth of the observations.
// Both give the same samples and metrics bit for bit.
TEST_F(ControlCallTest, AHeldAnswerGivesTheSamplesOfAClientThatAnswersEveryTickWithIt) {
  constexpr int kHold = 10;
  const auto run = [&](bool batched) {
    v1::ControlStart start = Arm3(0.02);
    v1::ControlState& state = *start.add_states();
    state.set_name("computed_at");
    ControlResult out;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    auto stream = stub_->Control(&context);
    v1::ControlRequest message;
    *message.mutable_start() = start;
    stream->Write(message);
    v1::ControlResponse response;
    v1::ControlAction& action = *message.mutable_action();
    std::vector<double> held;
    std::int64_t computed_at = 0;
    while (stream->Read(&response)) {
      if (!response.has_observation()) {
        out.run.AddResponse(response);
        continue;
      }
      ++out.observations;
      const v1::Observation& x = response.observation();
      if (x.tick() % kHold == 0) {
        held = Pd(x);
        computed_at = x.tick();
      }
      action.mutable_u()->Assign(held.begin(), held.end());
      action.mutable_states()->Clear();
      action.add_states(static_cast<double>(computed_at));
      action.set_tick(x.tick());
      action.set_hold_ticks(batched ? kHold - 1 : 0);
      stream->Write(message);
    }
    stream->WritesDone();
    out.status = stream->Finish();
    return out;
  };
  const ControlResult every_tick = run(false);
  const ControlResult batched = run(true);
  ASSERT_TRUE(every_tick.status.ok()) << every_tick.status.error_message();
  ASSERT_TRUE(batched.status.ok()) << batched.status.error_message();
  EXPECT_EQ(every_tick.observations, 2000);
  EXPECT_EQ(batched.observations, 2000 / kHold);
  const CollectedRun& a = every_tick.run;
  const CollectedRun& b = batched.run;
  ASSERT_TRUE(a.has_summary && b.has_summary);
  EXPECT_EQ(b.summary.reason(), v1::END_REASON_COMPLETED);
  ASSERT_EQ(a.header.signals_size(), b.header.signals_size());
  bool has_state = false;
  for (int i = 0; i < a.header.signals_size(); ++i) {
    const auto column = static_cast<std::size_t>(i);
    has_state |= a.header.signals(i).name() == "computed_at";
    ASSERT_EQ(a.columns[column].size(), b.columns[column].size());
    ASSERT_FALSE(a.columns[column].empty());
    EXPECT_EQ(0, std::memcmp(a.columns[column].data(), b.columns[column].data(),
                             a.columns[column].size() * sizeof(double)))
        << a.header.signals(i).name();
  }
  EXPECT_TRUE(has_state);
  EXPECT_EQ(a.summary.steps(), b.summary.steps());
  ASSERT_EQ(a.summary.metrics_size(), b.summary.metrics_size());
  for (const auto& [name, value] : a.summary.metrics()) {
    ASSERT_TRUE(b.summary.metrics().contains(name)) << name;
    EXPECT_EQ(b.summary.metrics().at(name), value) << name;
  }
}

TEST_F(ControlCallTest, TicksComeAtTheControlPeriod) {
  v1::ControlStart start = Arm3(0.01);
  start.mutable_options()->set_control_period(1e-4);  // every 10th physics step
  std::vector<double> times;
  const ControlResult r = Control(*stub_, start, [&](const v1::Observation& x) {
    times.push_back(x.t());
    EXPECT_EQ(x.tick() + 1, static_cast<std::int64_t>(times.size()));
    EXPECT_EQ(x.ddq_ref_size(), 3);
    return Pd(x);
  });
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  ASSERT_EQ(times.size(), 100u);
  EXPECT_NEAR(times[1] - times[0], 1e-4, 1e-12);
}

TEST_F(ControlCallTest, AnAnswerOfTheWrongSizeIsRefusedNamingU) {
  const ControlResult r = Control(*stub_, Arm3(0.01), [](const v1::Observation& x) {
    return x.tick() < 3 ? Pd(x) : std::vector<double>{1.0, 2.0};
  });
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(r.status.error_message(), HasSubstr("u: must have 3 values (one per joint), got 2"));
  EXPECT_THAT(r.status.error_message(), HasSubstr("tick 3"));
  // The run still ends with its summary, saying why.
  ASSERT_TRUE(r.run.has_summary);
  EXPECT_EQ(r.run.summary.reason(), v1::END_REASON_CANCELLED);
  EXPECT_THAT(r.run.summary.detail(), HasSubstr("u: must have 3 values"));
}

TEST_F(ControlCallTest, ANonFiniteAnswerIsRefusedNamingItsIndex) {
  const ControlResult r = Control(*stub_, Arm3(0.01), [](const v1::Observation&) {
    return std::vector<double>{0.0, 0.0, std::numeric_limits<double>::quiet_NaN()};
  });
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(r.status.error_message(), HasSubstr("u[2]: must be finite, got nan"));
}

// The lockstep, enforced: a client that answers each observation twice, or sends answers ahead,
// would otherwise have them applied to later ticks (u1 applied as 0, 1000, 1, 1001, …). Every
// answer echoes its observation's tick; any other tick is refused at once.
// Over TCP: a client that writes more answers than it reads observations relies on the
// transport buffering them (the in-process transport hands a message over only to a waiting
// read, so such a client and the server would block in their writes at once).
TEST(ControlCallTcpTest, AnAnswerForAnotherTickIsRefusedNamingActionTick) {
  ServerOptions options = testing::TestOptions();
  options.listen = "127.0.0.1:0";
  auto server = testing::StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = v1::ArmBench::NewStub(grpc::CreateChannel(
      "127.0.0.1:" + std::to_string(server->port()), grpc::InsecureChannelCredentials()));
  struct Case {
    const char* name;
    Answers answers;
    std::string message;  // the whole status message
  };
  const std::vector<Case> cases = {
      {"twice",
       [](const v1::Observation& x) {
         return std::vector<Answer>{{x.tick(), Pd(x)}, {x.tick(), Pd(x)}};
       },
       "action.tick: must be 1 (the latest Observation's tick), got 0: an answer to an "
       "earlier tick (sent twice, or stale) (t = 1e-05 s)"},
      {"stale",
       [](const v1::Observation& x) {
         return std::vector<Answer>{{x.tick() < 3 ? x.tick() : x.tick() - 1, Pd(x)}};
       },
       "action.tick: must be 3 (the latest Observation's tick), got 2: an answer to an "
       "earlier tick (sent twice, or stale) (t = 3e-05 s)"},
      {"early",
       [](const v1::Observation& x) { return std::vector<Answer>{{x.tick() + 1, Pd(x)}}; },
       "action.tick: must be 0 (the latest Observation's tick), got 1: an answer to a tick "
       "not observed yet (sent ahead) (t = 0 s)"},
      {"5000 ahead",
       [](const v1::Observation& x) { return std::vector<Answer>{{x.tick() + 5000, Pd(x)}}; },
       "action.tick: must be 0 (the latest Observation's tick), got 5000: an answer to a tick "
       "not observed yet (sent ahead) (t = 0 s)"},
      // 5,000 answers at once after the first observation, none echoing a
      // tick (an old client): the first is taken for tick 0, the second refused.
      {"a burst without ticks",
       [](const v1::Observation& x) {
         std::vector<Answer> burst;
         if (x.tick() == 0) {
           for (int i = 0; i < 5000; ++i) burst.push_back({0, {double(i), 0, 0}});
         }
         return burst;
       },
       "action.tick: must be 1 (the latest Observation's tick), got 0: an answer to an "
       "earlier tick (sent twice, or stale) (t = 1e-05 s)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const ControlResult r = ControlAnswering(*stub, Arm3(0.01), c.answers);
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(r.status.error_message(), c.message);
    // The run ends at the refused tick with its summary saying why; no answer was applied to a
    // tick it was not sent for.
    ASSERT_TRUE(r.run.has_summary);
    EXPECT_EQ(r.run.summary.reason(), v1::END_REASON_CANCELLED);
    EXPECT_EQ(r.run.summary.detail(), c.message);
    EXPECT_LE(r.observations, 4);
  }
  // The server serves the next call, whose answers echo their ticks.
  EXPECT_TRUE(Control(*stub, Arm3(0.002), Pd).status.ok());
}

TEST_F(ControlCallTest, ASilentClientIsCancelledAfterTheTickTimeoutAndFreesItsWorker) {
  v1::ControlStart start = Arm3(1.0);
  start.set_tick_timeout(0.2);
  const auto begin = std::chrono::steady_clock::now();
  const ControlResult r = Control(*stub_, start, [](const v1::Observation& x) {
    return x.tick() < 10 ? std::optional(Pd(x)) : std::nullopt;
  });
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::CANCELLED);
  ASSERT_TRUE(r.run.has_summary);
  EXPECT_EQ(r.run.summary.reason(), v1::END_REASON_CANCELLED);
  EXPECT_THAT(r.run.summary.detail(), HasSubstr("no u within the tick timeout of 0.2 s (tick 10"));
  // The call's status says the same (it was gRPC's "Cancelled on the server side").
  EXPECT_EQ(r.status.error_message(), r.run.summary.detail());
  EXPECT_LT(took, 30.0);  // bounded: not the call's own 60 s deadline
  // The worker is free again: both workers take a run.
  EXPECT_TRUE(server_->service().pool().WaitIdle(std::chrono::steady_clock::now() +
                                                 std::chrono::seconds(10)));
  EXPECT_TRUE(testing::Simulate(*stub_, testing::ShortArm3(0.01)).status.ok());
}

TEST_F(ControlCallTest, TheFirstMessageMustBeAStart) {
  grpc::ClientContext context;
  auto stream = stub_->Control(&context);
  v1::ControlRequest action;
  action.mutable_action()->add_u(1.0);
  stream->Write(action);
  stream->WritesDone();
  v1::ControlResponse response;
  EXPECT_FALSE(stream->Read(&response));
  const grpc::Status status = stream->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("start: the first message must be a ControlStart"));
}

TEST_F(ControlCallTest, AClientThatSendsNoStartIsCancelledAfterTheDefaultTickTimeout) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto stream = stub_->Control(&context);
  v1::ControlResponse response;
  const auto begin = std::chrono::steady_clock::now();
  EXPECT_FALSE(stream->Read(&response));  // the server gives up after its default of 10 s
  const grpc::Status status = stream->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_LT(std::chrono::steady_clock::now() - begin, std::chrono::seconds(30));
  // The server's reason, not gRPC's "Cancelled on the server side".
  EXPECT_EQ(status.error_message(), "the client sent no ControlStart within 10 s");
}

TEST_F(ControlCallTest, BadStartsAreRefusedNamingTheField) {
  const auto never = [](const v1::Observation&) -> std::optional<std::vector<double>> {
    ADD_FAILURE() << "no tick expected";
    return std::nullopt;
  };
  v1::ControlStart start = Arm3(0.01);
  start.set_tick_timeout(-1);
  ControlResult r = Control(*stub_, start, never);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(r.status.error_message(), HasSubstr("tick_timeout: must be > 0 and <= 600 s, got -1"));
  // The value with the digits that show the violation (six digits would say "got 600").
  start.set_tick_timeout(600.0001);
  r = Control(*stub_, start, never);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(r.status.error_message(), "tick_timeout: must be > 0 and <= 600 s, got 600.0001");
  start.set_tick_timeout(std::numeric_limits<double>::quiet_NaN());
  r = Control(*stub_, start, never);
  EXPECT_EQ(r.status.error_message(), "tick_timeout: must be > 0 and <= 600 s, got nan");

  start = Arm3(0.01);
  start.mutable_options()->set_dt(-1);
  r = Control(*stub_, start, never);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(r.status.error_message(), HasSubstr("options.dt: must be > 0"));

  start = Arm3(0.01);
  start.add_set("controller.pd.kp=5");  // a Control request has no controller
  r = Control(*stub_, start, never);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(r.status.error_message(), HasSubstr("set[0]: controller: no such field"));
}

// Proto3 refuses a string that is not UTF-8; the generated handler's Read then just failed
// (the call ended as if the client had sent no start). Named like Simulate's and Sweep's.
TEST_F(ControlCallTest, InvalidUtf8InTheStartIsRefusedNamingTheField) {
  const auto never = [](const v1::Observation&) -> std::optional<std::vector<double>> {
    ADD_FAILURE() << "no tick expected";
    return std::nullopt;
  };
  v1::ControlStart start = Arm3(0.01);
  start.set_label("pd\xff");
  ControlResult r = Control(*stub_, start, never);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(r.status.error_message(), "start.label: must be valid UTF-8, byte 2 of 3 is not");

  start = Arm3(0.01);
  auto* segment = start.mutable_faults()->add_actuators()->add_segments();
  segment->set_rho("0.5\xc3");
  r = Control(*stub_, start, never);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(r.status.error_message(),
            "start.faults.actuators[0].segments[0].rho: must be valid UTF-8, byte 3 of 4 is not");
  // The server serves the next call.
  EXPECT_EQ(Control(*stub_, Arm3(0.002), Pd).status.error_code(), grpc::StatusCode::OK);
}

TEST_F(ControlCallTest, SetEntriesOverrideTheStart) {
  v1::ControlStart start = Arm3(1.0);
  start.add_set("options.duration=0.001");
  start.add_set("summary_only=true");
  const ControlResult r = Control(*stub_, start, Pd);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(r.observations, 100);
  EXPECT_EQ(r.run.header.total_steps(), 100);
  EXPECT_TRUE(r.run.chunk_sizes.empty());
}

TEST_F(ControlCallTest, IsAdmittedThroughTheWorkerPool) {
  ServerOptions options = testing::TestOptions();
  options.workers = 1;
  options.max_queue = 0;
  auto server = testing::StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  // While the Control run holds the only worker, a Simulate is refused at once.
  grpc::Status busy;
  const ControlResult r = Control(*stub, Arm3(0.002), [&](const v1::Observation& x) {
    if (x.tick() == 5) busy = testing::Simulate(*stub, testing::ShortArm3(0.01)).status;
    return Pd(x);
  });
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(busy.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << busy.error_message();
  EXPECT_TRUE(server->service().pool().WaitIdle(std::chrono::steady_clock::now() +
                                                std::chrono::seconds(10)));
  EXPECT_TRUE(testing::Simulate(*stub, testing::ShortArm3(0.01)).status.ok());
}

// Sizes before anything is parsed, costs before admission.
TEST_F(ControlCallTest, OversizedAndCostlyStartsAreRefusedNamingTheBound) {
  const auto never = [](const v1::Observation&) -> std::optional<std::vector<double>> {
    ADD_FAILURE() << "no tick expected";
    return std::nullopt;
  };
  v1::ControlStart start = Arm3(0.01);
  for (int i = 0; i < 65; ++i) start.add_set("options.duration=0.01");
  ControlResult r = Control(*stub_, start, never);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(r.status.error_message(), "set: must have <= 64 entries (server limit), got 65");

  start = Arm3(0.01);
  start.set_label(std::string(300, 'x'));
  r = Control(*stub_, start, never);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(r.status.error_message(), "label: must be <= 256 bytes (server limit), got 300");

  start = Arm3(100.0);  // over --max-duration 60
  r = Control(*stub_, start, never);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(r.status.error_message(), HasSubstr("options.duration: must be <= 60 s"));
  EXPECT_FALSE(r.run.has_header);
}

// A throw inside the run (standing for bad_alloc) ends the call INTERNAL naming the run; the
// worker slot is given back and the server goes on serving.
TEST_F(ControlCallTest, AThrowInsideTheRunEndsTheCallInternalAndTheServerStaysUp) {
  server_->service().SetRunHookForTesting([](const std::string& run_id) {
    if (run_id == "r000001") throw std::bad_alloc();
  });
  const ControlResult failed = Control(*stub_, Arm3(0.01), Pd);
  EXPECT_EQ(failed.status.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_THAT(failed.status.error_message(), HasSubstr("run r000001 failed inside the server"));
  EXPECT_TRUE(server_->service().WaitIdle(std::chrono::steady_clock::now() +
                                          std::chrono::seconds(10)));
  EXPECT_EQ(server_->service().pool().pending(), 0);
  const ControlResult next = Control(*stub_, Arm3(0.001), Pd);
  EXPECT_TRUE(next.status.ok()) << next.status.error_message();
}

// A client that takes long over an answer parks its worker slot: with the only worker held by
// the Control run, a Simulate is admitted while the client thinks, and the run then goes on.
TEST(ControlCallParkTest, AClientThatThinksLongFreesItsWorkerMeanwhile) {
  ServerOptions options = testing::TestOptions();
  options.workers = 1;
  options.max_queue = 0;
  // The ordinary call stands for another client: the one in-process channel carries both.
  options.max_queue_per_connection = 1;
  auto server = testing::StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  grpc::Status meanwhile;
  const ControlResult r = Control(*stub, Arm3(0.001), [&](const v1::Observation& x) {
    if (x.tick() == 2) {
      // The client thinks until its run has parked (after 1 s without an answer), then the
      // other call comes: admitted only because the worker is free.
      EXPECT_TRUE(server->service().pool().WaitUntil(
          [](const WorkerPool::Counts& c) { return c.parked == 1; },
          std::chrono::steady_clock::now() + std::chrono::seconds(30)));
      meanwhile = testing::Simulate(*stub, testing::ShortArm3(0.01)).status;
    }
    return Pd(x);
  });
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(r.observations, 100);
  EXPECT_TRUE(meanwhile.ok()) << meanwhile.error_message();
  EXPECT_TRUE(server->service().pool().WaitIdle(std::chrono::steady_clock::now() +
                                                std::chrono::seconds(10)));
}

// A Control client that never reads must not keep its worker until the stall timeout (with
// --workers 1, an ordinary 0.05 s Simulate beside it would wait about that long): a write its
// receive window holds back parks the run's worker slot as a Simulate's full stream does.
// Over TCP (the HTTP/2 window is what holds the writes back), with no stall timeout at all: the
// ordinary Simulate, queued behind the Control run on the only worker, completes only if that
// worker is handed over while the Control run is still live.
TEST(ControlCallParkTest, AClientThatDoesNotReadHoldsNoWorkerWhileAnOrdinaryCallWaits) {
  ServerOptions options = testing::TestOptions();
  options.listen = "127.0.0.1:0";
  options.workers = 1;
  options.max_queue = 1;
  options.stall_timeout = 0;  // never: only parking can free the worker
  auto server = testing::StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = v1::ArmBench::NewStub(grpc::CreateChannel(
      "127.0.0.1:" + std::to_string(server->port()), grpc::InsecureChannelCredentials()));

  grpc::ClientContext control_context;
  control_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  auto control = stub->Control(&control_context);
  v1::ControlRequest first;
  *first.mutable_start() = Arm3(60.0);
  // Every step recorded in 1000-sample chunks (~220 KB): the client's window fills fast.
  first.mutable_start()->mutable_options()->set_decimation(1);
  first.mutable_start()->mutable_options()->set_chunk_samples(1000);
  ASSERT_TRUE(control->Write(first));
  v1::ControlResponse header;
  ASSERT_TRUE(control->Read(&header));  // admitted: it holds the only worker
  ASSERT_TRUE(header.has_header());
  // From here on the client never reads: it answers every tick blindly (the ticks are known),
  // until the server stops reading too and the call is cancelled.
  std::thread answers([&] {
    v1::ControlRequest answer;
    answer.mutable_action()->mutable_u()->Resize(3, 0.0);
    for (std::int64_t tick = 0;; ++tick) {
      answer.mutable_action()->set_tick(tick);
      if (!control->Write(answer)) return;
    }
  });

  // Queued behind the Control run (FIFO): it runs only on the worker the Control run frees.
  // Another client, on a connection of its own (one connection holds at most its share).
  grpc::ChannelArguments own_connection;
  own_connection.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  auto other = v1::ArmBench::NewStub(
      grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(server->port()),
                                grpc::InsecureChannelCredentials(), own_connection));
  grpc::ClientContext ordinary_context;
  ordinary_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  const testing::SimulateResult ordinary =
      testing::Simulate(*other, testing::ShortArm3(0.05), &ordinary_context);
  EXPECT_TRUE(ordinary.status.ok()) << ordinary.status.error_message();
  EXPECT_EQ(ordinary.run.summary.reason(), v1::END_REASON_COMPLETED);
  // The Control call is still live, parked on its full stream.
  EXPECT_EQ(server->service().live_calls(), 1);
  EXPECT_EQ(server->service().pool().parked(), 1);

  control_context.TryCancel();
  answers.join();
  v1::ControlResponse rest;
  while (control->Read(&rest)) {
  }
  EXPECT_EQ(control->Finish().error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_TRUE(server->service().WaitIdle(std::chrono::steady_clock::now() +
                                         std::chrono::seconds(30)));
}

// The tick timeout's reason reaches a client over TCP as the call's status too (the cancel
// carries it: server/status.h, CancelWithStatus).
TEST(ControlCallTcpTest, TheTickTimeoutsReasonIsTheCallsStatusOverTcp) {
  ServerOptions options = testing::TestOptions();
  options.listen = "127.0.0.1:0";
  auto server = testing::StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = v1::ArmBench::NewStub(grpc::CreateChannel(
      "127.0.0.1:" + std::to_string(server->port()), grpc::InsecureChannelCredentials()));
  v1::ControlStart start = Arm3(1.0);
  start.set_tick_timeout(0.1);
  const ControlResult r = Control(*stub, start, [](const v1::Observation& x) {
    return x.tick() < 2 ? std::optional(Pd(x)) : std::nullopt;
  });
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_EQ(r.status.error_message(),
            "the client sent no u within the tick timeout of 0.1 s (tick 2, t = 2e-05 s)");
}

}  // namespace
}  // namespace armbench::server
