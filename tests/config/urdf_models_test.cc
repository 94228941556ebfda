#include "config/urdf_models.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "config/translate.h"
#include "scenes/model_catalogue.h"
#include "scenes/urdf_arm.h"

namespace armbench::config {
namespace {

using ::testing::HasSubstr;

absl::StatusOr<ResolvedRun> ResolveScene(const std::string& preset, const v1::Scene& scene) {
  return ResolveScenario(preset, scene, {}, {}, {});
}

TEST(UrdfModelsTest, AModelOrUrdfReplacesThePresetsLinks) {
  v1::Scene scene;
  scene.mutable_arm()->set_model("panda");
  auto run = ResolveScene("paper-arm3", scene);
  ASSERT_TRUE(run.ok()) << run.status();
  EXPECT_TRUE(run->scenario.scene.arm.links.empty());
  EXPECT_EQ(run->scenario.scene.arm.model, "panda");

  v1::Scene urdf;
  urdf.mutable_arm()->set_urdf(std::string(scenes::FindBundledModel("ur5")->urdf));
  run = ResolveScene("paper-arm3", urdf);
  ASSERT_TRUE(run.ok()) << run.status();
  EXPECT_TRUE(run->scenario.scene.arm.links.empty());
  EXPECT_TRUE(run->scenario.scene.arm.model.empty());
  EXPECT_EQ(run->scenario.scene.arm.urdf, urdf.arm().urdf());
  // The text round-trips through the resolved scenario.
  EXPECT_EQ(ScenarioToProto(run->scenario, kDefaultChunkSamples).scene().arm().urdf(),
            urdf.arm().urdf());
}

TEST(UrdfModelsTest, OneDescriptionAtATime) {
  v1::Scene scene;
  scene.mutable_arm()->set_model("panda");
  scene.mutable_arm()->add_links();
  const absl::Status s = ResolveScene("", scene).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()),
              HasSubstr("scene.arm: give one of links, urdf and model, not several"));
}

TEST(UrdfModelsTest, UrdfOverOneMegabyteIsResourceExhausted) {
  v1::Scene scene;
  scene.mutable_arm()->set_urdf(std::string(scenes::kMaxUrdfBytes + 1, ' '));
  const absl::Status s = ResolveScene("", scene).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(s.message()), HasSubstr("scene.arm.urdf: must be <= 1048576 bytes"));
}

TEST(UrdfModelsTest, TheResolvedScenarioCarriesTheModelAndTheSaturationFlag) {
  v1::Scene scene;
  scene.mutable_arm()->set_model("ur5");
  scene.mutable_arm()->set_saturate_at_effort_limits(true);
  auto run = ResolveScene("", scene);
  ASSERT_TRUE(run.ok()) << run.status();
  EXPECT_TRUE(run->scenario.scene.arm.saturate_at_effort_limits);
  const v1::Scenario out = ScenarioToProto(run->scenario, kDefaultChunkSamples);
  EXPECT_EQ(out.scene().arm().model(), "ur5");
  EXPECT_TRUE(out.scene().arm().saturate_at_effort_limits());
}

TEST(UrdfModelsTest, ListModelsShowsBothArmsWithTheirLimits) {
  const v1::ListModelsResponse models = DescribeModels();
  ASSERT_EQ(models.models_size(), 2);
  const v1::ModelInfo& panda = models.models(0);
  EXPECT_EQ(panda.name(), "panda");
  EXPECT_EQ(panda.dof(), 7);
  ASSERT_EQ(panda.joints_size(), 7);
  EXPECT_EQ(panda.joints(0).name(), "panda_joint1");
  EXPECT_EQ(panda.joints(0).effort_limit(), 87.0);
  EXPECT_EQ(panda.joints(6).effort_limit(), 12.0);
  EXPECT_EQ(panda.joints(3).upper(), -0.0698);
  EXPECT_THAT(panda.urdf(), HasSubstr("Gaz"));
  const v1::ModelInfo& ur5 = models.models(1);
  EXPECT_EQ(ur5.name(), "ur5");
  EXPECT_EQ(ur5.dof(), 6);
  EXPECT_EQ(ur5.joints(5).effort_limit(), 28.0);
  EXPECT_EQ(ur5.joints(0).type(), "revolute");
}

}  // namespace
}  // namespace armbench::config
