// The service end to end over an in-process channel: results, tagging, validation, admission,
// cancellation.

#include "server/service.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <future>
#include <latch>
#include <limits>
#include <map>
#include <new>
#include <thread>

#include "controllers/pd.h"
#include "scenarios/presets.h"
#include "sim/simulation.h"
#include "tests/server/test_server.h"

namespace armbench::server {
namespace {

using ::testing::HasSubstr;
using testing::CollectedRun;
using testing::ShortArm3;
using testing::TestOptions;

// The library's own run of a preset with one controller and a duration override.
struct DirectRun {
  std::unique_ptr<sim::Trajectory> trajectory;
  sim::RunResult result;
};
DirectRun RunDirectly(const std::string& preset, const std::string& law, double duration) {
  scenarios::Scenario s = *scenarios::FindPreset(preset);
  s.controller = *scenarios::TunedController(law, preset);
  s.options.duration = duration;
  auto simulation = sim::Simulation::Create(s);
  EXPECT_TRUE(simulation.ok()) << simulation.status();
  DirectRun out;
  out.trajectory = std::make_unique<sim::Trajectory>(**simulation);
  out.result = (*simulation)->Run(out.trajectory.get());
  return out;
}

// Bit-for-bit equality of two columns (NaN included).
bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

void ExpectSameSamples(const CollectedRun& streamed, const sim::Trajectory& direct) {
  ASSERT_TRUE(streamed.has_header);
  for (int i = 0; i < streamed.header.signals_size(); ++i) {
    const std::string& name = streamed.header.signals(i).name();
    const std::vector<double>* column = direct.column(name);
    ASSERT_NE(column, nullptr) << name;
    EXPECT_TRUE(SameBits(streamed.columns[static_cast<std::size_t>(i)], *column))
        << name << ": " << streamed.columns[static_cast<std::size_t>(i)].size() << " streamed vs "
        << column->size() << " direct values";
  }
}

void ExpectSameMetrics(const v1::RunSummary& summary, const sim::Metrics& metrics) {
  for (const auto& [name, value] : metrics.Named()) {
    const auto it = summary.metrics().find(std::string(name));
    if (value.has_value()) {
      ASSERT_NE(it, summary.metrics().end()) << name;
      EXPECT_EQ(it->second, *value) << name;
    } else {
      EXPECT_EQ(it, summary.metrics().end()) << name << " is undefined but was sent";
    }
  }
}

class ServiceTest : public ::testing::Test {
 protected:
  void StartWith(const ServerOptions& options) {
    server_ = testing::StartServer(options);
    ASSERT_NE(server_, nullptr);
    stub_ = testing::InProcessStub(*server_);
  }
  void SetUp() override { StartWith(TestOptions()); }

  // Waits (without a bound on speed) until no run is admitted.
  void WaitUntilIdle() {
    ASSERT_TRUE(server_->service().WaitIdle(std::chrono::steady_clock::now() +
                                            std::chrono::seconds(60)));
  }

  std::unique_ptr<Server> server_;
  std::unique_ptr<v1::ArmBench::Stub> stub_;
};

TEST_F(ServiceTest, SimulateStreamsExactlyTheLibrarysSamplesAndMetrics) {
  v1::SimulateRequest request = ShortArm3(2.0);
  request.mutable_options()->set_chunk_samples(777);  // not a divisor: a partial last chunk
  const auto streamed = testing::Simulate(*stub_, request);
  ASSERT_TRUE(streamed.status.ok()) << streamed.status.error_message();
  const DirectRun direct = RunDirectly("paper-arm3", "proposed", 2.0);

  ExpectSameSamples(streamed.run, *direct.trajectory);
  ASSERT_TRUE(streamed.run.has_summary);
  const v1::RunSummary& summary = streamed.run.summary;
  EXPECT_EQ(summary.reason(), v1::END_REASON_COMPLETED);
  EXPECT_EQ(summary.steps(), direct.result.steps);
  EXPECT_EQ(summary.samples(), direct.result.samples);
  EXPECT_EQ(summary.end_time(), direct.result.end_time);
  ExpectSameMetrics(summary, direct.result.metrics);
  EXPECT_FALSE(streamed.run.message_after_summary);
}

// Over the wire: a diverged run's tail comes after its regular chunks, flagged,
// counted from 0, bit for bit the library's; the summary counts it apart from the samples.
TEST_F(ServiceTest, ADivergedRunStreamsItsTailAfterTheRegularChunks) {
  v1::SimulateRequest request;
  request.set_preset("paper-mimo2-reversed");
  request.mutable_controller()->mutable_song_huang();
  request.mutable_options()->set_duration(1.0);
  request.mutable_options()->set_chunk_samples(10);  // the tail spans several chunks
  const auto streamed = testing::Simulate(*stub_, request);
  ASSERT_TRUE(streamed.status.ok()) << streamed.status.error_message();
  const DirectRun direct = RunDirectly("paper-mimo2-reversed", "song_huang", 1.0);
  ASSERT_EQ(direct.result.reason, sim::EndReason::kDiverged);
  ASSERT_GT(direct.result.tail_samples, 10);

  EXPECT_EQ(streamed.run.header.divergence_tail_steps(), sim::kDivergenceTailSteps);
  ExpectSameSamples(streamed.run, *direct.trajectory);
  const v1::RunSummary& summary = streamed.run.summary;
  EXPECT_EQ(summary.reason(), v1::END_REASON_DIVERGED);
  EXPECT_EQ(summary.samples(), direct.result.samples);
  EXPECT_EQ(summary.tail_samples(), direct.result.tail_samples);
  EXPECT_EQ(streamed.run.tail_samples, direct.result.tail_samples);
  EXPECT_FALSE(streamed.run.regular_after_tail);
  EXPECT_EQ(streamed.run.tail_chunk_starts.front(), 0);
  EXPECT_EQ(streamed.run.tail_chunk_starts.back(), 10 * ((direct.result.tail_samples - 1) / 10));
  for (int i = 0; i < streamed.run.header.signals_size(); ++i) {
    const std::string& name = streamed.run.header.signals(i).name();
    EXPECT_TRUE(SameBits(streamed.run.tail_columns[static_cast<std::size_t>(i)],
                         *direct.trajectory->tail_column(name)))
        << name;
  }
  EXPECT_EQ(streamed.run.tail_columns[0].back(), summary.end_time());

  // A completed run sends no tail.
  const auto completed = testing::Simulate(*stub_, ShortArm3(0.05));
  ASSERT_TRUE(completed.status.ok());
  EXPECT_EQ(completed.run.tail_samples, 0);
  EXPECT_EQ(completed.run.summary.tail_samples(), 0);
}

TEST_F(ServiceTest, HeaderDescribesTheResolvedRun) {
  const auto streamed = testing::Simulate(*stub_, ShortArm3(0.5));
  ASSERT_TRUE(streamed.status.ok()) << streamed.status.error_message();
  const v1::RunHeader& h = streamed.run.header;
  const scenarios::RunOptions preset = scenarios::FindPreset("paper-arm3")->options;
  const std::int64_t steps = std::llround(0.5 / preset.dt);
  EXPECT_EQ(h.dof(), 3);
  EXPECT_EQ(h.total_steps(), steps);
  EXPECT_EQ(h.expected_samples(), (steps + preset.decimation - 1) / preset.decimation);
  EXPECT_EQ(h.server_version(), ServerVersion());
  EXPECT_FALSE(h.run_id().empty());
  auto simulation = sim::Simulation::Create(*scenarios::FindPreset("paper-arm3"));
  ASSERT_TRUE(simulation.ok());
  const std::vector<sim::SignalInfo>& signals = (*simulation)->signals();
  ASSERT_EQ(h.signals_size(), static_cast<int>(signals.size()));
  for (int i = 0; i < h.signals_size(); ++i) {
    EXPECT_EQ(h.signals(i).name(), signals[static_cast<std::size_t>(i)].name);
    EXPECT_EQ(h.signals(i).width(), signals[static_cast<std::size_t>(i)].width);
    EXPECT_EQ(h.signals(i).unit(), signals[static_cast<std::size_t>(i)].unit);
  }
  // The metric table, with the arm's units; the summary's keys are among its names.
  ASSERT_EQ(h.metrics_size(), static_cast<int>((*simulation)->metrics().size()));
  EXPECT_EQ(h.metrics(0).name(), "rms_e");
  EXPECT_EQ(h.metrics(0).unit(), "rad");
  EXPECT_TRUE(h.metrics(0).lower_is_better());
  for (const auto& entry : streamed.run.summary.metrics()) {
    const std::string& name = entry.first;  // (clang 14 cannot capture a structured binding)
    EXPECT_TRUE(std::any_of(h.metrics().begin(), h.metrics().end(),
                            [&](const v1::MetricInfo& m) { return m.name() == name; }))
        << name;
  }
  // Every default filled in: the preset's tuning and options, with the override.
  EXPECT_EQ(h.scenario().preset(), "paper-arm3");
  EXPECT_EQ(h.scenario().options().duration(), 0.5);
  EXPECT_EQ(h.scenario().options().dt(), preset.dt);
  EXPECT_EQ(h.scenario().options().decimation(), preset.decimation);
  ASSERT_TRUE(h.scenario().controller().has_proposed());
  EXPECT_EQ(h.scenario().controller().proposed().k(), 100.0);
  EXPECT_EQ(h.scenario().controller().proposed().nussbaum().kind(),
            v1::NUSSBAUM_KIND_EXP_SQ_COS);
  EXPECT_EQ(h.scenario().scene().arm().links_size(), 3);
  EXPECT_EQ(h.scenario().faults().actuators_size(), 3);
}

// A parameter moved by `set`: the header's scenario shows the value used, the bindings applied
// and the bound fields at it; a payload event is in its scene, with the header's warning.
TEST_F(ServiceTest, TheHeaderShowsTheParamsUsedAndThePayload) {
  v1::SimulateRequest request = ShortArm3(0.05);
  request.set_preset("paper-arm3-payload");
  request.add_set("params.t_fault=0.02");
  request.add_set("params.severity=0.5");
  const auto streamed = testing::Simulate(*stub_, request);
  ASSERT_TRUE(streamed.status.ok()) << streamed.status.error_message();
  const v1::Scenario& s = streamed.run.header.scenario();
  EXPECT_EQ(s.params().at("t_fault"), 0.02);
  EXPECT_EQ(s.params().at("severity"), 0.5);
  EXPECT_EQ(s.bindings().at("scene.payloads.0.mass"), "1.0*severity");
  EXPECT_EQ(s.faults().actuators(2).segments(1).t_start(), 0.02);
  ASSERT_EQ(s.scene().payloads_size(), 1);
  EXPECT_EQ(s.scene().payloads(0).t(), 0.02);
  EXPECT_EQ(s.scene().payloads(0).mass(), 0.5);
  EXPECT_EQ(streamed.run.summary.fault_time(), 0.02);
  EXPECT_THAT(streamed.run.header.warnings(),
              ::testing::Contains(HasSubstr("scene.payloads[0]: at t = 0.02 s the last link "
                                            "takes a 0.5 kg payload")));
}

TEST_F(ServiceTest, ChunksAreBoundedInSamplesAndCoverTheRunInOrder) {
  v1::SimulateRequest request = ShortArm3(0.03);
  request.mutable_options()->set_dt(1e-5);
  request.mutable_options()->set_decimation(1);
  request.mutable_options()->set_chunk_samples(400);
  const auto streamed = testing::Simulate(*stub_, request);
  ASSERT_TRUE(streamed.status.ok());
  std::int64_t next = 0;
  for (std::size_t i = 0; i < streamed.run.chunk_sizes.size(); ++i) {
    EXPECT_LE(streamed.run.chunk_sizes[i], 400);
    EXPECT_EQ(streamed.run.chunk_starts[i], next);
    next += streamed.run.chunk_sizes[i];
  }
  EXPECT_EQ(next, 3000);
}

TEST_F(ServiceTest, ChunksShrinkToTheServersByteBound) {
  ServerOptions o = TestOptions();
  o.max_chunk_bytes = 64 * 1024;
  StartWith(o);
  v1::SimulateRequest request = ShortArm3(0.3);
  request.mutable_options()->set_chunk_samples(100000);
  const auto streamed = testing::Simulate(*stub_, request);
  ASSERT_TRUE(streamed.status.ok());
  const int per_chunk = streamed.run.header.chunk_samples();
  EXPECT_LE(per_chunk * 28 * 8, o.max_chunk_bytes);  // 28 doubles per sample for m = 3
  for (int n : streamed.run.chunk_sizes) EXPECT_LE(n, per_chunk);
}

TEST_F(ServiceTest, SummaryOnlySendsNoChunksButTheSameMetrics) {
  v1::SimulateRequest request = ShortArm3(0.5);
  request.set_summary_only(true);
  const auto streamed = testing::Simulate(*stub_, request);
  ASSERT_TRUE(streamed.status.ok());
  EXPECT_TRUE(streamed.run.chunk_sizes.empty());
  const DirectRun direct = RunDirectly("paper-arm3", "proposed", 0.5);
  ExpectSameMetrics(streamed.run.summary, direct.result.metrics);
}

TEST_F(ServiceTest, CompareTagsEveryMessageWithItsRunAndSummarisesEachRun) {
  ServerOptions o = TestOptions();
  o.workers = 3;
  StartWith(o);
  v1::CompareRequest request;
  request.set_preset("paper-arm3");
  request.mutable_options()->set_duration(1.0);
  request.mutable_options()->set_chunk_samples(100);
  request.add_runs()->mutable_controller()->mutable_proposed();
  auto* known = request.add_runs();
  known->set_label("known");
  known->mutable_controller()->mutable_proposed_known();
  request.add_runs()->mutable_controller()->mutable_pd()->set_kp(300.0);

  grpc::ClientContext context;
  auto reader = stub_->Compare(&context, request);
  std::map<std::string, CollectedRun> runs;
  std::map<std::string, std::pair<int, int>> first_last;  // message positions of each run
  v1::CompareResponse response;
  for (int position = 0; reader->Read(&response); ++position) {
    runs[response.label()].AddResponse(response);
    auto [it, fresh] = first_last.try_emplace(response.label(), position, position);
    it->second.second = position;
  }
  ASSERT_TRUE(reader->Finish().ok());
  ASSERT_EQ(runs.size(), 3u);
  const std::pair<std::string, std::string> expected[] = {
      {"proposed", "proposed"}, {"known", "proposed_known"}, {"pd", "pd"}};
  for (const auto& [label, law] : expected) {
    SCOPED_TRACE(label);
    const CollectedRun& run = runs[label];
    ASSERT_TRUE(run.has_header);
    ASSERT_TRUE(run.has_summary);
    EXPECT_FALSE(run.message_before_header);
    EXPECT_FALSE(run.message_after_summary);
    EXPECT_EQ(run.summary.reason(), v1::END_REASON_COMPLETED);
    // Concurrent runs give the bits of a run alone.
    scenarios::Scenario s = *scenarios::FindPreset("paper-arm3");
    s.controller = *scenarios::TunedController(law, s.name);
    s.options.duration = 1.0;
    if (law == "pd") s.controller.params.As<controllers::PdParams>().kp = 300.0;
    auto simulation = sim::Simulation::Create(s);
    ASSERT_TRUE(simulation.ok());
    sim::Trajectory direct(**simulation);
    const sim::RunResult result = (*simulation)->Run(&direct);
    ExpectSameSamples(run, direct);
    ExpectSameMetrics(run.summary, result.metrics);
  }
  EXPECT_EQ(runs["pd"].header.scenario().controller().pd().kp(), 300.0);
  // The runs overlapped: each one's messages interleave with another's.
  int overlapping = 0;
  for (const auto& [a, ra] : first_last) {
    for (const auto& [b, rb] : first_last) {
      if (a < b && ra.first < rb.second && rb.first < ra.second) ++overlapping;
    }
  }
  EXPECT_GT(overlapping, 0);
}

// ---- Validation ----------------------------------------------------------------------------

struct BadRequest {
  std::string name;
  std::function<void(v1::SimulateRequest&)> edit;
  grpc::StatusCode code;
  std::string field;  // what the message must name
};

class InvalidSimulateTest : public ServiceTest,
                            public ::testing::WithParamInterface<BadRequest> {};

TEST_P(InvalidSimulateTest, IsRefusedNamingTheFieldAndTheServerServesTheNextRequest) {
  v1::SimulateRequest request = ShortArm3(0.05);
  GetParam().edit(request);
  const auto refused = testing::Simulate(*stub_, request);
  EXPECT_EQ(refused.status.error_code(), GetParam().code) << refused.status.error_message();
  EXPECT_THAT(refused.status.error_message(), HasSubstr(GetParam().field));
  EXPECT_FALSE(refused.run.has_header);

  const auto next = testing::Simulate(*stub_, ShortArm3(0.05));
  EXPECT_TRUE(next.status.ok()) << next.status.error_message();
  EXPECT_EQ(next.run.summary.reason(), v1::END_REASON_COMPLETED);
}

void ThreeActuators(v1::SimulateRequest& r, const std::string& rho0) {
  for (int i = 0; i < 3; ++i) {
    auto* segment = r.mutable_faults()->add_actuators()->add_segments();
    segment->set_rho(i == 0 ? rho0 : "1");
  }
}

const BadRequest kBadRequests[] = {
    {"NegativeGain",
     [](auto& r) { r.mutable_controller()->mutable_proposed()->set_k(-1); },
     grpc::StatusCode::INVALID_ARGUMENT, "controller.proposed.k: must be > 0, got -1"},
    {"NanNuRate",
     [](auto& r) { r.mutable_controller()->mutable_proposed()->mutable_nu()->set_c(NAN); },
     grpc::StatusCode::INVALID_ARGUMENT, "controller.proposed.nu.c"},
    {"NegativeThetaHat0",
     [](auto& r) { r.mutable_controller()->mutable_song_huang()->set_theta_hat0(-0.5); },
     grpc::StatusCode::INVALID_ARGUMENT, "controller.song_huang.theta_hat0"},
    {"UnknownNussbaumKind",
     [](auto& r) {
       r.mutable_controller()->mutable_proposed()->mutable_nussbaum()->set_kind(
           static_cast<v1::NussbaumKind>(42));
     },
     grpc::StatusCode::INVALID_ARGUMENT, "controller.proposed.nussbaum.kind"},
    {"InfiniteDt", [](auto& r) { r.mutable_options()->set_dt(INFINITY); },
     grpc::StatusCode::INVALID_ARGUMENT, "options.dt"},
    {"ControlPeriodNotAMultiple",
     [](auto& r) {
       r.mutable_options()->set_dt(1e-4);
       r.mutable_options()->set_control_period(1.5e-4);
     },
     grpc::StatusCode::INVALID_ARGUMENT, "options.control_period"},
    {"ZeroDecimation", [](auto& r) { r.mutable_options()->set_decimation(0); },
     grpc::StatusCode::INVALID_ARGUMENT, "options.decimation"},
    {"ZeroChunk", [](auto& r) { r.mutable_options()->set_chunk_samples(0); },
     grpc::StatusCode::INVALID_ARGUMENT, "options.chunk_samples"},
    {"UnknownPreset", [](auto& r) { r.set_preset("paper-arm7"); },
     grpc::StatusCode::INVALID_ARGUMENT, "preset"},
    {"UnknownVariable", [](auto& r) { ThreeActuators(r, "0.9+x"); },
     grpc::StatusCode::INVALID_ARGUMENT, "faults.actuators[0].segments[0].rho"},
    {"BadSyntax", [](auto& r) { ThreeActuators(r, "0.9+*"); },
     grpc::StatusCode::INVALID_ARGUMENT, "faults.actuators[0].segments[0].rho"},
    {"TooFewActuators",
     [](auto& r) { r.mutable_faults()->add_actuators()->add_segments()->set_rho("1"); },
     grpc::StatusCode::INVALID_ARGUMENT, "faults.actuators"},
    {"ClearAndGiveActuators",
     [](auto& r) {
       ThreeActuators(r, "1");
       r.mutable_faults()->set_clear_actuators(true);
     },
     grpc::StatusCode::INVALID_ARGUMENT, "faults.clear_actuators"},
    {"ClearAndGiveDisturbances",
     [](auto& r) {
       for (const char* d : {"0", "0", "0"}) r.mutable_faults()->add_disturbances(d);
       r.mutable_faults()->set_clear_disturbances(true);
     },
     grpc::StatusCode::INVALID_ARGUMENT,
     "faults.clear_disturbances: must be false when faults.disturbances is given"},
    {"WrongDisturbanceDimension",
     [](auto& r) { r.mutable_faults()->add_disturbances("0"); },
     grpc::StatusCode::INVALID_ARGUMENT, "faults.disturbances: 1 expressions for a 3-joint plant"},
    {"WrongInitialStateDimension",
     [](auto& r) {
       r.mutable_scene()->add_q0(0.1);
       r.mutable_scene()->add_q0(0.2);
     },
     grpc::StatusCode::INVALID_ARGUMENT, "scene.q0"},
    {"NegativeLinkMass",
     [](auto& r) {
       auto* arm = r.mutable_scene()->mutable_arm();
       for (int i = 0; i < 3; ++i) arm->add_links()->set_mass(i == 1 ? -2.0 : 0.5);
     },
     grpc::StatusCode::INVALID_ARGUMENT, "scene.arm.links[1].mass"},
    {"BothReferenceKinds",
     [](auto& r) {
       r.mutable_reference()->add_sinusoids();
       r.mutable_reference()->add_positions("sin(t)");
     },
     grpc::StatusCode::INVALID_ARGUMENT, "reference"},
    {"ReferenceWithoutDerivatives",
     [](auto& r) {
       for (int i = 0; i < 3; ++i) r.mutable_reference()->add_positions("sin(t)");
     },
     grpc::StatusCode::INVALID_ARGUMENT, "reference.velocities: required with reference.positions"},
    {"OpenLoopWrongDimension",
     [](auto& r) { r.mutable_controller()->mutable_open_loop()->add_torques("1"); },
     grpc::StatusCode::INVALID_ARGUMENT, "controller.open_loop.torques"},
    {"SaturationNotPositive",
     [](auto& r) {
       for (double limit : {10.0, 0.0, 10.0}) r.mutable_faults()->add_saturation_limits(limit);
     },
     grpc::StatusCode::INVALID_ARGUMENT, "faults.saturation_limits[1]"},
    {"DurationOverTheServerLimit", [](auto& r) { r.mutable_options()->set_duration(1e4); },
     grpc::StatusCode::RESOURCE_EXHAUSTED, "options.duration: must be <= 60"},
    {"StepsOverTheServerLimit", [](auto& r) { r.mutable_options()->set_dt(1e-9); },
     grpc::StatusCode::RESOURCE_EXHAUSTED, "options.dt: duration / dt must be <= 10000000"},
    {"TooManyLinks",
     [](auto& r) {
       auto* arm = r.mutable_scene()->mutable_arm();
       for (int i = 0; i < 100; ++i) arm->add_links();
     },
     grpc::StatusCode::RESOURCE_EXHAUSTED, "scene.arm.links"},
    {"OversizedRequest",
     [](auto& r) { r.mutable_faults()->add_disturbances(std::string(5 << 20, '1')); },
     grpc::StatusCode::RESOURCE_EXHAUSTED, ""},
    // Expressions over the 4096-byte limit: refused by size, valid or not, the field named (and
    // the message small: quoted whole, 10 KB of text would exceed gRPC's 8 KiB header limit).
    {"LongInvalidExpression",
     [](auto& r) { ThreeActuators(r, "0.9+" + std::string(10 << 10, 'x')); },
     grpc::StatusCode::RESOURCE_EXHAUSTED,
     "faults.actuators[0].segments[0].rho: must be <= 4096 bytes (server limit), got 10244"},
    {"HugeValidExpression",
     [](auto& r) {
       std::string sum = "0";
       while (sum.size() < (600 << 10)) sum += "+0";
       for (int i = 0; i < 3; ++i) r.mutable_faults()->add_disturbances(i == 1 ? sum : "0");
     },
     grpc::StatusCode::RESOURCE_EXHAUSTED, "faults.disturbances[1]: must be <= 4096 bytes"},
    {"LongReferenceExpression",
     [](auto& r) {
       for (int i = 0; i < 3; ++i) {
         r.mutable_reference()->add_positions(i == 2 ? std::string(5000, '1') : "0");
       }
     },
     grpc::StatusCode::RESOURCE_EXHAUSTED, "reference.positions[2]: must be <= 4096 bytes"},
    // Hostile values at the edges: huge counts, steps beyond int64, extreme doubles, control
    // characters, invalid UTF-8, overlaps that only every digit tells apart.
    {"HundredThousandSegments",
     [](auto& r) {
       auto* actuator = r.mutable_faults()->add_actuators();
       for (int i = 0; i < 100000; ++i) actuator->add_segments()->set_rho("0.5");
     },
     grpc::StatusCode::RESOURCE_EXHAUSTED,
     "faults.actuators[0].segments: must have <= 256 entries (server limit), got 100000"},
    {"ControlPeriodBeyondInt64Steps",
     [](auto& r) { r.mutable_options()->set_control_period(1e14); },  // 1e19 steps of dt
     grpc::StatusCode::RESOURCE_EXHAUSTED,
     "options.control_period: control_period / dt must be <= 10000000 steps (server limit "
     "--max-steps), got 1e+19"},
    {"SmallestDoubleDt", [](auto& r) { r.mutable_options()->set_dt(5e-324); },
     grpc::StatusCode::RESOURCE_EXHAUSTED,
     "options.dt: duration / dt must be <= 10000000 steps (server limit --max-steps), got inf"},
    {"MostNegativeDecimation",
     [](auto& r) { r.mutable_options()->set_decimation(std::numeric_limits<int>::min()); },
     grpc::StatusCode::INVALID_ARGUMENT, "options.decimation: must be >= 1, got -2147483648"},
    {"NulInExpression",
     [](auto& r) { ThreeActuators(r, std::string("1\0+q9", 5)); },
     grpc::StatusCode::INVALID_ARGUMENT,
     "faults.actuators[0].segments[0].rho: must not contain control characters, got 0x00 at "
     "byte 1 of 5"},
    {"NumberBeyondADouble", [](auto& r) { ThreeActuators(r, "1e999"); },
     grpc::StatusCode::INVALID_ARGUMENT,
     "faults.actuators[0].segments[0].rho: the number '1e999' is out of range of a double"},
    {"LonePlus", [](auto& r) { ThreeActuators(r, "+"); }, grpc::StatusCode::INVALID_ARGUMENT,
     "faults.actuators[0].segments[0].rho: incomplete expression, '+' lacks an operand"},
    {"InvalidUtf8", [](auto& r) { ThreeActuators(r, "0.5\xff"); },
     grpc::StatusCode::INVALID_ARGUMENT,
     "faults.actuators[0].segments[0].rho: must be valid UTF-8, byte 3 of 4 is not"},
    {"OverlapPrintsEveryDigit",
     [](auto& r) {
       auto* actuator = r.mutable_faults()->add_actuators();
       auto* a = actuator->add_segments();
       a->set_t_start(0);
       a->set_t_end(1.0000001);
       auto* b = actuator->add_segments();
       b->set_t_start(1.0000000999);
       r.mutable_faults()->add_actuators();
       r.mutable_faults()->add_actuators();
     },
     grpc::StatusCode::INVALID_ARGUMENT,
     "faults.actuators[0].segments[1]: [1.0000000999, inf) overlaps "
     "faults.actuators[0].segments[0] [0, 1.0000001)"},
    {"PayloadOnTheAnalyticPlant",
     [](auto& r) {
       r.set_preset("paper-mimo2");
       r.mutable_scene()->add_payloads()->set_mass(1.0);
     },
     grpc::StatusCode::INVALID_ARGUMENT, "scene.payloads: payload events need an arm scene"},
    {"PayloadInertiaNotPositiveDefinite",
     [](auto& r) {
       v1::PayloadEvent* p = r.mutable_scene()->add_payloads();
       p->mutable_inertia_diag()->set_x(0.01);
       p->mutable_inertia_diag()->set_y(0.01);
     },
     grpc::StatusCode::INVALID_ARGUMENT,
     "scene.payloads[0].inertia: must be positive definite (every eigenvalue > 0), got "
     "eigenvalues (0, 0.01, 0.01)"},
    {"UnknownParameter", [](auto& r) { r.add_set("params.t_fualt=1"); },
     grpc::StatusCode::INVALID_ARGUMENT,
     "set[0]: params.t_fualt: the scenario declares no parameter 't_fualt' (declared: t_fault"},
};

INSTANTIATE_TEST_SUITE_P(EveryClass, InvalidSimulateTest, ::testing::ValuesIn(kBadRequests),
                         [](const auto& test) { return test.param.name; });

// A metric beyond a double (|u| = 1e160: ∫‖u‖² dt overflows) is absent, with the reason, never
// inf.
TEST_F(ServiceTest, AMetricThatOverflowsIsAbsentWithTheReason) {
  v1::SimulateRequest request = ShortArm3(0.001);
  auto* open_loop = request.mutable_controller()->mutable_open_loop();
  for (int i = 0; i < 3; ++i) open_loop->add_torques("1e160");
  const auto result = testing::Simulate(*stub_, request);
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  ASSERT_TRUE(result.run.has_summary);
  for (const auto& [name, value] : result.run.summary.metrics()) {
    EXPECT_TRUE(std::isfinite(value)) << name << " = " << value;
  }
  EXPECT_EQ(result.run.summary.metrics().count("u_energy"), 0u);
  EXPECT_EQ(result.run.summary.metrics().at("max_abs_u"), 1e160);
  EXPECT_THAT(result.run.summary.undefined_metrics().at("u_energy"), HasSubstr("not finite (inf)"));
}

// An exception inside a run (standing for bad_alloc on a chunk) ends that call INTERNAL, names
// the run, and the server goes on serving (never std::terminate).
TEST_F(ServiceTest, AThrowInsideARunEndsItsCallInternalAndTheServerStaysUp) {
  server_->service().SetRunHookForTesting([](const std::string& run_id) {
    if (run_id == "r000001") throw std::bad_alloc();
  });
  const auto failed = testing::Simulate(*stub_, ShortArm3(0.05));
  EXPECT_EQ(failed.status.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_THAT(failed.status.error_message(), HasSubstr("run r000001 failed inside the server"));
  EXPECT_FALSE(failed.run.has_summary);
  WaitUntilIdle();
  EXPECT_EQ(server_->service().pool().pending(), 0);
  const auto next = testing::Simulate(*stub_, ShortArm3(0.05));
  EXPECT_TRUE(next.status.ok()) << next.status.error_message();
  EXPECT_EQ(next.run.summary.reason(), v1::END_REASON_COMPLETED);
}

// Admission comes before the simulation is built: with every slot taken, a request whose
// build would fail (an unknown variable, found only when the expressions compile) is refused
// as busy, so nothing of it was built.
TEST_F(ServiceTest, ABusyServerRefusesBeforeBuildingTheSimulation) {
  ServerOptions o = TestOptions();
  o.workers = 1;
  o.max_queue = 0;
  StartWith(o);
  std::latch started(1), release(1);
  server_->service().SetRunHookForTesting([&](const std::string&) {
    started.count_down();
    release.wait();
  });
  auto busy = std::async(std::launch::async, [&] { return testing::Simulate(*stub_, ShortArm3(0.05)); });
  started.wait();
  v1::SimulateRequest unbuildable = ShortArm3(0.05);
  ThreeActuators(unbuildable, "q42");
  EXPECT_EQ(testing::Simulate(*stub_, unbuildable).status.error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
  release.count_down();
  EXPECT_TRUE(busy.get().status.ok());
  // Once free, the same request is built and its error is the field's.
  const auto refused = testing::Simulate(*stub_, unbuildable);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(refused.status.error_message(), HasSubstr("faults.actuators[0].segments[0].rho"));
}

// Invalid expressions just under the size limit: INVALID_ARGUMENT naming the field, quoting
// only the start of the text, so the status stays far below gRPC's header limit.
TEST_F(ServiceTest, AnInvalidLongExpressionIsQuotedShortly) {
  const std::string long_name(4000, 'x');
  const std::string cases[] = {"0.9+" + long_name, "0.9+*" + std::string(4000, '1'),
                               "1=" + long_name, long_name + "+"};
  for (const std::string& rho : cases) {
    v1::SimulateRequest request = ShortArm3(0.05);
    ThreeActuators(request, rho);
    const auto refused = testing::Simulate(*stub_, request);
    EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << refused.status.error_message().substr(0, 200);
    EXPECT_THAT(refused.status.error_message(),
                HasSubstr("faults.actuators[0].segments[0].rho: "));
    EXPECT_LT(refused.status.error_message().size(), 600u) << refused.status.error_message();
    EXPECT_THAT(refused.status.error_message(), HasSubstr("…"));
  }
  EXPECT_TRUE(testing::Simulate(*stub_, ShortArm3(0.05)).status.ok());
}

TEST(ToGrpcTest, KeepsTheCodeAndCapsTheMessageAtACharacterBoundary) {
  const grpc::Status small = ToGrpc(absl::InvalidArgumentError("options.dt: must be > 0"));
  EXPECT_EQ(small.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(small.error_message(), "options.dt: must be > 0");

  std::string big = "preset: unknown '";
  while (big.size() < 100'000) big += "ρ";  // two bytes each: a cut may fall inside one
  const grpc::Status capped = ToGrpc(absl::InvalidArgumentError(big));
  EXPECT_EQ(capped.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_LE(capped.error_message().size(), kMaxStatusMessageBytes);
  EXPECT_TRUE(capped.error_message().starts_with("preset: unknown 'ρρ"));
  EXPECT_TRUE(capped.error_message().ends_with("ρ…")) << capped.error_message();
}

TEST_F(ServiceTest, ComputedTorqueNeedsAnArmScene) {
  v1::SimulateRequest request;
  request.set_preset("paper-mimo2");
  request.mutable_options()->set_duration(0.1);
  request.mutable_controller()->mutable_computed_torque();
  const auto refused = testing::Simulate(*stub_, request);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(refused.status.error_message(), HasSubstr("controller.computed_torque"));
}

grpc::Status CompareStatus(v1::ArmBench::Stub& stub, const v1::CompareRequest& request) {
  grpc::ClientContext context;
  auto reader = stub.Compare(&context, request);
  v1::CompareResponse response;
  while (reader->Read(&response)) {
  }
  return reader->Finish();
}

TEST_F(ServiceTest, CompareRefusesBadRunsNamingTheRun) {
  v1::CompareRequest request;
  request.set_preset("paper-arm3");
  request.mutable_options()->set_duration(0.05);
  EXPECT_THAT(CompareStatus(*stub_, request).error_message(), HasSubstr("runs: must have >= 1"));

  request.add_runs()->mutable_controller()->mutable_pd();
  request.add_runs()->mutable_controller()->mutable_pd()->set_kp(-3);
  request.mutable_runs(1)->set_label("pd-soft");
  grpc::Status status = CompareStatus(*stub_, request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("runs[1].controller.pd.kp: must be > 0, got -3"));

  // The cheap checks come before any run is built: a duplicate label is found first.
  request.mutable_runs(1)->clear_label();
  status = CompareStatus(*stub_, request);
  EXPECT_THAT(status.error_message(), HasSubstr("runs[1].label: must be unique"));
  request.mutable_runs(1)->mutable_controller()->mutable_pd()->set_kp(3);
  status = CompareStatus(*stub_, request);
  EXPECT_THAT(status.error_message(), HasSubstr("runs[1].label: must be unique"));

  // A label is tagged on every message of its run: a long one is refused by size (a 1 MB label
  // made 202 MB of output), in a message that still fits in a header.
  request.mutable_runs(0)->set_label(std::string(100'000, 'a'));
  request.mutable_runs(1)->set_label(std::string(100'000, 'a'));
  status = CompareStatus(*stub_, request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(status.error_message(),
            "runs[0].label: must be <= 256 bytes (server limit), got 100000");
  request.mutable_runs(0)->clear_label();

  request.mutable_runs(1)->set_label("pd-soft");
  request.add_runs();
  status = CompareStatus(*stub_, request);
  EXPECT_THAT(status.error_message(), HasSubstr("runs[2].controller: must select"));

  request.mutable_runs()->RemoveLast();
  EXPECT_TRUE(CompareStatus(*stub_, request).ok());
}

TEST_F(ServiceTest, CompareOfMoreRunsThanTheServerHoldsIsRefusedAtOnce) {
  v1::CompareRequest request;
  request.set_preset("paper-arm3");
  request.mutable_options()->set_duration(0.05);
  for (int i = 0; i < 5; ++i) {  // workers 2 + queue 2
    auto* run = request.add_runs();
    run->set_label(std::to_string(i));
    run->mutable_controller()->mutable_pd();
  }
  const grpc::Status refused = CompareStatus(*stub_, request);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  // A limit of this server, named with its flags, not "server busy …, retry later": retrying
  // could never help.
  EXPECT_EQ(refused.error_message(),
            "runs: must have <= 4 runs on this server (server limit --workers 2 + --max-queue 2: "
            "a Compare's runs are admitted together), got 5");
  request.mutable_runs()->RemoveLast();
  EXPECT_TRUE(CompareStatus(*stub_, request).ok());
}

TEST_F(ServiceTest, ListPresetsGivesEveryPresetFullyResolved) {
  grpc::ClientContext context;
  v1::ListPresetsResponse response;
  ASSERT_TRUE(stub_->ListPresets(&context, {}, &response).ok());
  ASSERT_EQ(response.presets_size(), static_cast<int>(scenarios::Presets().size()));
  for (const v1::Preset& p : response.presets()) {
    EXPECT_FALSE(p.description().empty());
    EXPECT_EQ(p.scenario().preset(), p.name());
    EXPECT_TRUE(p.scenario().controller().params_case() != v1::Controller::PARAMS_NOT_SET);
    EXPECT_GT(p.scenario().scene().q0_size(), 0);
    EXPECT_EQ(p.controllers_size(), static_cast<int>(controllers::Controllers().size()));
  }
  EXPECT_EQ(response.presets(0).name(), "paper-arm3");
  EXPECT_TRUE(response.presets(1).scenario().scene().has_paper_mimo2());
}

// A unary call's end is counted as a stream's is: a flood of them (the flood's ListPresets round)
// arms the memory check that gives their freed memory back (CallRegistry::NoteCallEnded).
TEST_F(ServiceTest, UnaryCallsCountTheirEnds) {
  const CallRegistry& calls = server_->service().calls();
  const std::uint64_t before = calls.ended_calls();
  constexpr int kCalls = 3;
  for (int i = 0; i < kCalls; ++i) {
    grpc::ClientContext context;
    v1::ListPresetsResponse response;
    ASSERT_TRUE(stub_->ListPresets(&context, {}, &response).ok());
  }
  grpc::ClientContext context;
  v1::ListRunsResponse runs;  // refused: this server keeps no store
  EXPECT_EQ(stub_->ListRuns(&context, {}, &runs).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  // A call's end (OnDone) may come after its client has the status; the memory check that
  // the ends armed comes after them (bounded wait, no bound on speed asserted).
  EXPECT_TRUE(calls.WaitForWatchdog(
      [&] { return calls.ended_calls() - before >= kCalls + 1; },
      std::chrono::steady_clock::now() + std::chrono::seconds(30)));
  EXPECT_EQ(calls.ended_calls() - before, static_cast<std::uint64_t>(kCalls + 1));
}

TEST_F(ServiceTest, ListControllersGivesEachParameterItsDefaultBoundsAndDoc) {
  grpc::ClientContext context;
  v1::ListControllersRequest request;
  request.set_preset("paper-mimo2");
  v1::ListControllersResponse response;
  ASSERT_TRUE(stub_->ListControllers(&context, request, &response).ok());
  ASSERT_EQ(response.controllers_size(), static_cast<int>(controllers::Controllers().size()));
  std::map<std::string, v1::ParamInfo> proposed;
  for (const v1::ControllerInfo& c : response.controllers()) {
    EXPECT_FALSE(c.description().empty());
    for (const v1::ParamInfo& p : c.params()) {
      EXPECT_FALSE(p.doc().empty()) << c.name() << "." << p.name();
      if (c.name() == "proposed") proposed[p.name()] = p;
    }
  }
  EXPECT_EQ(proposed["k"].default_value(), "100");
  EXPECT_EQ(proposed["k"].bounds(), "> 0");
  EXPECT_EQ(proposed["lambda1"].default_value(), "10");  // the preset's tuning
  EXPECT_EQ(proposed["lambda1"].unit(), "1/s");
  EXPECT_EQ(proposed["nussbaum.kind"].type(), v1::PARAM_TYPE_ENUM);
  EXPECT_THAT(proposed["nussbaum.kind"].choices(), ::testing::Contains("zeta2_sin"));
  EXPECT_EQ(proposed["core.kind"].default_value(), "mimo");
}

// ---- Admission and cancellation ---------------------------------------------------------------

// A long paper-arm3 run in small chunks, so that its stream stays open for the test.
v1::SimulateRequest LongRun() {
  v1::SimulateRequest r = ShortArm3(20.0);
  r.mutable_options()->set_chunk_samples(50);
  return r;
}

// A deadline for calls that must come back promptly: a hang fails as DEADLINE_EXCEEDED.
std::unique_ptr<grpc::ClientContext> Within(std::chrono::seconds limit) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() + limit);
  return context;
}

// A short run, asked again while the server answers RESOURCE_EXHAUSTED, for at most `bound`
// (a worker that a cancelled call frees is free again at once, but the server learns of the
// cancel asynchronously).
testing::SimulateResult AShortRunRetriedWhileBusy(v1::ArmBench::Stub& stub,
                                                  std::chrono::seconds bound) {
  const auto start = std::chrono::steady_clock::now();
  testing::SimulateResult admitted;
  do {
    admitted = testing::Simulate(stub, ShortArm3(0.05), Within(std::chrono::seconds(5)).get());
  } while (admitted.status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED &&
           std::chrono::steady_clock::now() - start < bound);
  return admitted;
}

TEST_F(ServiceTest, CancelledCallFreesItsWorkerForTheNextCall) {
  ServerOptions o = TestOptions();
  o.workers = 1;
  o.max_queue = 0;
  StartWith(o);

  grpc::ClientContext first;
  auto reader = stub_->Simulate(&first, LongRun());
  v1::SimulateResponse response;
  ASSERT_TRUE(reader->Read(&response));  // header
  ASSERT_TRUE(reader->Read(&response));  // a chunk: the run is on the worker
  ASSERT_TRUE(response.has_chunk());

  // The worker is busy and there is no queue: refused at once (not after a wait).
  const auto refused =
      testing::Simulate(*stub_, ShortArm3(0.05), Within(std::chrono::seconds(5)).get());
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << refused.status.error_message();
  EXPECT_THAT(refused.status.error_message(), HasSubstr("--workers 1"));

  first.TryCancel();
  while (reader->Read(&response)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);

  // The client's cancel ends its call at once on its side; the server learns of it, stops the
  // run within one chunk and frees the worker right after: admitted within 2 s, retrying.
  const testing::SimulateResult admitted =
      AShortRunRetriedWhileBusy(*stub_, std::chrono::seconds(2));
  EXPECT_TRUE(admitted.status.ok()) << admitted.status.error_message();
}

// A run of 3.6e8 steps spends ~11 s in its pre-run check of ρ (the paper's faults vary with t)
// before its header. A client that gives up during it frees the worker at once: the check polls
// the call's cancellation. Without the poll the slot stays held for the whole check.
TEST_F(ServiceTest, AClientThatLeavesDuringAVeryLongRunsPreRunCheckFreesItsWorker) {
  ServerOptions o = TestOptions();
  o.workers = 1;
  o.max_queue = 0;
  o.max_duration = 3600.0;
  o.max_steps = 1'000'000'000;
  StartWith(o);
  v1::SimulateRequest very_long = ShortArm3(3600.0);
  very_long.set_summary_only(true);
  grpc::ClientContext leaving;
  leaving.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(300));
  auto reader = stub_->Simulate(&leaving, very_long);
  v1::SimulateResponse response;
  EXPECT_FALSE(reader->Read(&response)) << "no header before the check is over";
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);

  const testing::SimulateResult admitted =
      AShortRunRetriedWhileBusy(*stub_, std::chrono::seconds(5));
  EXPECT_TRUE(admitted.status.ok()) << admitted.status.error_message();
}

// Once a call's status has reached its client, its runs no longer count against admission:
// the handler returns only after its worker is free.
TEST_F(ServiceTest, AFinishedCallNeverStillHoldsItsWorker) {
  ServerOptions o = TestOptions();
  o.workers = 1;
  o.max_queue = 0;
  StartWith(o);
  for (int i = 0; i < 20; ++i) {
    const auto run =
        testing::Simulate(*stub_, ShortArm3(0.01), Within(std::chrono::seconds(30)).get());
    ASSERT_TRUE(run.status.ok()) << "call " << i << ": " << run.status.error_message();
  }
}

TEST_F(ServiceTest, ExpiredDeadlineStopsTheRun) {
  ServerOptions o = TestOptions();
  o.workers = 1;
  o.max_queue = 0;
  StartWith(o);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(300));
  const auto expired = testing::Simulate(*stub_, LongRun(), &context);
  EXPECT_EQ(expired.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  WaitUntilIdle();
  EXPECT_TRUE(testing::Simulate(*stub_, ShortArm3(0.05)).status.ok());
}

TEST_F(ServiceTest, QueuedCallRunsWhenTheWorkerFrees) {
  ServerOptions o = TestOptions();
  o.workers = 1;
  o.max_queue = 1;
  o.max_queue_per_connection = 1;  // the calls stand for two clients on one in-process channel
  StartWith(o);
  testing::SimulateResult first, second;
  std::thread a([&] { first = testing::Simulate(*stub_, ShortArm3(0.5)); });
  std::thread b([&] { second = testing::Simulate(*stub_, ShortArm3(0.5)); });
  a.join();
  b.join();
  EXPECT_TRUE(first.status.ok()) << first.status.error_message();
  EXPECT_TRUE(second.status.ok()) << second.status.error_message();
  EXPECT_TRUE(SameBits(first.run.columns[1], second.run.columns[1]));
}

TEST_F(ServiceTest, CancelledWhileQueuedLeavesTheQueue) {
  ServerOptions o = TestOptions();
  o.workers = 1;
  o.max_queue = 1;
  o.max_queue_per_connection = 1;  // the calls stand for two clients on one in-process channel
  StartWith(o);
  grpc::ClientContext running;
  auto reader = stub_->Simulate(&running, LongRun());
  v1::SimulateResponse response;
  ASSERT_TRUE(reader->Read(&response));
  ASSERT_TRUE(reader->Read(&response));  // running on the only worker

  grpc::ClientContext queued;
  auto waiting = stub_->Simulate(&queued, LongRun());
  ASSERT_TRUE(waiting->Read(&response));  // its header: admitted, queued
  ASSERT_TRUE(response.has_header());
  queued.TryCancel();
  while (waiting->Read(&response)) {
  }
  EXPECT_EQ(waiting->Finish().error_code(), grpc::StatusCode::CANCELLED);
  // Only the running call remains admitted: one more fits in the queue again.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (server_->service().pool().pending() != 1 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(server_->service().pool().pending(), 1);
  running.TryCancel();
  while (reader->Read(&response)) {
  }
  reader->Finish();
}

}  // namespace
}  // namespace armbench::server
