#include "server/translate.h"

#include <gmock/gmock.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <limits>

#include "absl/strings/str_split.h"
#include "scenes/presets.h"

namespace armbench::server {
namespace {

namespace pb = google::protobuf;
using controllers::ControllerKind;
using ::testing::HasSubstr;

absl::StatusOr<ResolvedRun> Resolve(const std::string& preset, const v1::SimulateRequest& r) {
  auto run = ResolveScenario(preset, r.scene(), r.faults(), r.reference(), r.options());
  if (!run.ok()) return run;
  if (absl::Status s = ApplyController(r.controller(), "", &run->scenario); !s.ok()) return s;
  return run;
}

TEST(TranslateTest, APresetWithoutOverridesIsThePreset) {
  for (const scenes::Scenario& preset : scenes::Presets()) {
    auto run = Resolve(preset.name, {});
    ASSERT_TRUE(run.ok()) << run.status();
    EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(
        ScenarioToProto(run->scenario, kDefaultChunkSamples),
        ScenarioToProto(preset, kDefaultChunkSamples)))
        << preset.name;
    EXPECT_EQ(run->chunk_samples, kDefaultChunkSamples);
  }
}

// The resolved scenario, sent back as overrides over nothing, resolves to itself: every field
// the library has survives the round trip (JSON included, as scenario files use it).
TEST(TranslateTest, EveryResolvedScenarioReplaysAsOverridesFromNothing) {
  for (const scenes::Scenario& preset : scenes::Presets()) {
    for (ControllerKind kind : controllers::kAllControllers) {
      scenes::Scenario s = preset;
      s.controller = kind;
      const v1::Scenario resolved = ScenarioToProto(s, 123);
      std::string json;
      ASSERT_TRUE(google::protobuf::util::MessageToJsonString(resolved, &json).ok());
      v1::Scenario parsed;
      ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &parsed).ok()) << json;
      v1::SimulateRequest request;
      *request.mutable_scene() = parsed.scene();
      *request.mutable_faults() = parsed.faults();
      *request.mutable_reference() = parsed.reference();
      *request.mutable_controller() = parsed.controller();
      *request.mutable_options() = parsed.options();
      auto replayed = Resolve("", request);
      ASSERT_TRUE(replayed.ok()) << replayed.status();
      replayed->scenario.name = preset.name;
      replayed->scenario.description = preset.description;
      v1::Scenario again = ScenarioToProto(replayed->scenario, replayed->chunk_samples);
      std::string diff;
      google::protobuf::util::MessageDifferencer differ;
      differ.ReportDifferencesToString(&diff);
      EXPECT_TRUE(differ.Compare(resolved, again))
          << preset.name << " " << controllers::ControllerName(kind) << ": " << diff;
    }
  }
}

TEST(TranslateTest, OverridesChangeOnlyWhatTheySet) {
  v1::SimulateRequest r;
  r.mutable_options()->set_duration(2.0);
  r.mutable_controller()->mutable_proposed()->set_k(50.0);
  r.mutable_controller()->mutable_proposed()->mutable_nu()->set_kind(v1::NU_KIND_CONSTANT);
  r.mutable_faults()->set_polarity(v1::POLARITY_NEGATIVE);
  auto run = Resolve("paper-arm3", r);
  ASSERT_TRUE(run.ok()) << run.status();
  const scenes::Scenario preset = *scenes::FindPreset("paper-arm3");
  const scenes::Scenario& s = run->scenario;
  EXPECT_EQ(s.options.duration, 2.0);
  EXPECT_EQ(s.options.dt, preset.options.dt);
  EXPECT_EQ(s.controllers.proposed.k, 50.0);
  EXPECT_EQ(s.controllers.proposed.lambda1, preset.controllers.proposed.lambda1);
  EXPECT_EQ(s.controllers.proposed.nu.kind, controllers::NuKind::kConstant);
  EXPECT_EQ(s.controllers.proposed.nu.nu0, preset.controllers.proposed.nu.nu0);
  EXPECT_EQ(s.faults.polarity, -1.0);
  EXPECT_EQ(s.faults.actuators.size(), preset.faults.actuators.size());
  EXPECT_EQ(s.scene.arm.links.size(), 3u);
}

TEST(TranslateTest, ZeroIsAnOverrideWhereZeroIsLegal) {
  v1::SimulateRequest r;
  r.mutable_controller()->mutable_proposed()->set_zeta0(0.0);
  r.mutable_controller()->mutable_proposed()->mutable_core()->set_include_s_term(false);
  auto run = Resolve("paper-arm3", r);
  ASSERT_TRUE(run.ok());
  EXPECT_EQ(run->scenario.controllers.proposed.zeta0, 0.0);
  EXPECT_FALSE(run->scenario.controllers.proposed.core.include_s_term);
}

TEST(TranslateTest, SelectingAControllerKeepsThePresetsTuningOfIt) {
  v1::SimulateRequest r;
  r.mutable_controller()->mutable_song_huang();
  auto run = Resolve("paper-mimo2", r);
  ASSERT_TRUE(run.ok());
  EXPECT_EQ(run->scenario.controller, ControllerKind::kSongHuang);
  EXPECT_EQ(run->scenario.controllers.song_huang.lambda1, 10.0);
  EXPECT_EQ(run->scenario.controllers.song_huang.nu.kind, controllers::NuKind::kConstant);
}

TEST(TranslateTest, ListsReplaceAndClearFlagsEmpty) {
  v1::SimulateRequest r;
  r.mutable_faults()->set_clear_actuators(true);
  r.mutable_faults()->set_clear_disturbances(true);
  for (double limit : {5.0, 6.0, 7.0}) r.mutable_faults()->add_saturation_limits(limit);
  r.mutable_scene()->add_q0(0.0);
  r.mutable_scene()->add_q0(0.0);
  r.mutable_scene()->add_q0(1.0);
  auto run = Resolve("paper-arm3", r);
  ASSERT_TRUE(run.ok());
  EXPECT_TRUE(run->scenario.faults.actuators.empty());
  EXPECT_TRUE(run->scenario.faults.disturbance.empty());
  EXPECT_EQ(run->scenario.faults.saturation, (std::vector<double>{5.0, 6.0, 7.0}));
  EXPECT_EQ(run->scenario.scene.q0, Eigen::Vector3d(0.0, 0.0, 1.0));
}

TEST(TranslateTest, NewListElementsStartFromTheDocumentedDefaults) {
  v1::SimulateRequest r;
  r.mutable_scene()->mutable_arm()->add_links()->set_mass(2.0);
  auto* segment = r.mutable_faults()->add_actuators()->add_segments();
  segment->set_t_start(1.0);
  r.mutable_reference()->add_sinusoids()->set_amplitude(0.3);
  auto run = Resolve("", r);
  ASSERT_TRUE(run.ok());
  const scenes::LinkSpec& link = run->scenario.scene.arm.links.at(0);
  EXPECT_EQ(link.mass, 2.0);
  EXPECT_EQ(link.length, scenes::LinkSpec{}.length);
  EXPECT_EQ(link.joint_axis, Eigen::Vector3d::UnitZ());
  const scenes::FaultSegment& seg = run->scenario.faults.actuators.at(0).at(0);
  EXPECT_EQ(seg.t_start, 1.0);
  EXPECT_EQ(seg.t_end, scenes::kForever);
  EXPECT_EQ(seg.rho, "1");
  EXPECT_EQ(run->scenario.reference.sinusoids.at(0).omega, 1.0);
}

TEST(TranslateTest, SceneKindFollowsTheOneof) {
  v1::SimulateRequest r;
  r.mutable_scene()->mutable_paper_mimo2();
  auto run = Resolve("paper-arm3", r);
  ASSERT_TRUE(run.ok());
  EXPECT_EQ(run->scenario.scene.kind, scenes::SceneKind::kPaperMimo2);
  EXPECT_TRUE(ScenarioToProto(run->scenario, 1).scene().has_paper_mimo2());
}

TEST(TranslateTest, ErrorsNameTheRequestField) {
  v1::SimulateRequest r;
  r.mutable_controller()->mutable_proposed()->mutable_core()->set_kind(
      static_cast<v1::CoreFunctionKind>(9));
  EXPECT_THAT(std::string(Resolve("paper-arm3", r).status().message()),
              HasSubstr("controller.proposed.core.kind: unknown value 9"));
  v1::SimulateRequest both;
  both.mutable_reference()->add_sinusoids();
  both.mutable_reference()->add_velocities("0");
  EXPECT_THAT(std::string(Resolve("paper-arm3", both).status().message()),
              HasSubstr("reference: give either"));
  v1::Controller c;
  c.mutable_pd();
  scenes::Scenario s;
  EXPECT_TRUE(ApplyController(c, "runs[3].", &s).ok());
  EXPECT_EQ(s.controller, ControllerKind::kPd);
}

TEST(TranslateTest, RequestFieldPathNestsTheSegmentsOfAnActuator) {
  EXPECT_EQ(RequestFieldPath("faults.actuators[2][0].rho: unknown variable 'x'"),
            "faults.actuators[2].segments[0].rho: unknown variable 'x'");
  EXPECT_EQ(RequestFieldPath("faults.actuators: 2 profiles for 3 actuators"),
            "faults.actuators: 2 profiles for 3 actuators");
  EXPECT_EQ(RequestFieldPath("options.dt: must be > 0"), "options.dt: must be > 0");
}

TEST(TranslateTest, EveryDescribedParameterIsAFieldOfItsProtoMessage) {
  const v1::ListControllersResponse described = DescribeControllers({});
  for (const v1::ControllerInfo& c : described.controllers()) {
    v1::Controller controller;
    auto* params = controller.GetReflection()->MutableMessage(
        &controller, v1::Controller::descriptor()->FindFieldByName(c.name()));
    ASSERT_NE(params, nullptr) << c.name();
    EXPECT_GT(c.params_size(), 0) << c.name();
    for (const v1::ParamInfo& p : c.params()) {
      const pb::Descriptor* d = params->GetDescriptor();
      const pb::FieldDescriptor* f = nullptr;
      for (absl::string_view part : absl::StrSplit(p.name(), '.')) {
        f = d->FindFieldByName(std::string(part));
        ASSERT_NE(f, nullptr) << c.name() << "." << p.name();
        d = f->message_type();
      }
    }
  }
}

TEST(TranslateTest, SummaryLeavesUndefinedMetricsOut) {
  sim::RunResult result;
  result.reason = sim::EndReason::kDiverged;
  result.detail = "dq2 over the bound";
  result.metrics.rms_e = 0.25;
  result.fault_time = scenes::kForever;
  const v1::RunSummary s = SummaryToProto(result);
  EXPECT_EQ(s.reason(), v1::END_REASON_DIVERGED);
  EXPECT_EQ(s.detail(), "dq2 over the bound");
  EXPECT_EQ(s.metrics().size(), 1u);
  EXPECT_EQ(s.metrics().at("rms_e"), 0.25);
  EXPECT_FALSE(s.has_fault_time());
  EXPECT_TRUE(s.partial_metrics());  // diverged: [0, end_time) only
}

TEST(TranslateTest, SummaryGivesANonFiniteMetricAReasonInsteadOfAValue) {
  sim::RunResult result;
  result.reason = sim::EndReason::kDiverged;
  result.end_time = 0.008;
  result.metrics.rms_e = 0.5;
  result.metrics.u_energy = std::numeric_limits<double>::infinity();
  result.metrics.iae = std::numeric_limits<double>::quiet_NaN();
  const v1::RunSummary s = SummaryToProto(result);
  EXPECT_EQ(s.metrics().size(), 1u);
  EXPECT_FALSE(s.metrics().contains("u_energy"));
  ASSERT_TRUE(s.undefined_metrics().contains("u_energy"));
  EXPECT_EQ(s.undefined_metrics().at("u_energy"),
            "not finite (inf) over [0, 0.008 s): the run diverged");
  EXPECT_TRUE(s.undefined_metrics().contains("iae"));
  result.reason = sim::EndReason::kCompleted;
  EXPECT_FALSE(SummaryToProto(result).partial_metrics());
}

}  // namespace
}  // namespace armbench::server
