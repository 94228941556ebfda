#include "config/controller_proto.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "controllers/proposed.h"
#include "scenarios/presets.h"

namespace armbench::config {
namespace {

using ::testing::HasSubstr;

TEST(ControllerProtoTest, TheRegistryAndTheProtoMatchOneToOne) {
  // Every row is a oneof field and back; every schema field is a proto field of its type and
  // every proto leaf a schema field; the enums' choices agree.
  EXPECT_TRUE(CheckControllerSchemas().ok()) << CheckControllerSchemas();
}

TEST(ControllerProtoTest, EveryRowExportsEveryProtoLeafSet) {
  for (const controllers::ControllerRow& row : controllers::Controllers()) {
    const v1::Controller c = ControllerToProto({row.name, row.defaults});
    const auto* field = c.GetReflection()->GetOneofFieldDescriptor(
        c, v1::Controller::descriptor()->FindOneofByName("params"));
    ASSERT_NE(field, nullptr) << row.name;
    EXPECT_EQ(field->name(), row.name);
  }
}

TEST(ControllerProtoTest, AppliesOnlyPresentFieldsAndNamesErrorsByPath) {
  auto row = controllers::FindController("proposed");
  ASSERT_TRUE(row.ok());
  controllers::Params params = (*row)->defaults;
  v1::ProposedParams msg;
  msg.mutable_nussbaum()->set_a(0.5);
  const base::FieldPath path = base::FieldPath().Field("controller").Field("proposed");
  ASSERT_TRUE(ApplyParams(**row, msg, path, params).ok());
  EXPECT_EQ(params.As<controllers::ProposedParams>().nussbaum.a, 0.5);
  EXPECT_EQ(params.As<controllers::ProposedParams>().k, controllers::ProposedParams{}.k);

  msg.mutable_core()->set_kind(static_cast<v1::CoreFunctionKind>(9));
  EXPECT_EQ(ApplyParams(**row, msg, path, params).message(),
            "controller.proposed.core.kind: unknown value 9");
}

TEST(ControllerProtoTest, AParameterThatDoesNotApplyToTheResolvedKindIsRefused) {
  auto row = controllers::FindController("proposed");
  ASSERT_TRUE(row.ok());
  const base::FieldPath path = base::FieldPath().Field("controller").Field("proposed");
  // The kind from the same request.
  controllers::Params params = (*row)->defaults;
  v1::ProposedParams msg;
  msg.mutable_nussbaum()->set_kind(v1::NUSSBAUM_KIND_ZETA2_SIN);
  msg.mutable_nussbaum()->set_a(0.5);
  EXPECT_EQ(ApplyParams(**row, msg, path, params).message(),
            "controller.proposed.nussbaum.a: applies only when nussbaum.kind is exp_sq_cos, got "
            "zeta2_sin");
  // The kind from the preset (already in `params`), the request setting b alone.
  params = (*row)->defaults;
  params.As<controllers::ProposedParams>().nussbaum.kind = controllers::NussbaumKind::kExpSin;
  msg.Clear();
  msg.mutable_nussbaum()->set_b(0.2);
  EXPECT_EQ(ApplyParams(**row, msg, path, params).message(),
            "controller.proposed.nussbaum.b: applies only when nussbaum.kind is exp_sq_cos, got "
            "exp_sin");
  // Where it applies it is taken.
  params = (*row)->defaults;
  msg.mutable_nussbaum()->set_kind(v1::NUSSBAUM_KIND_EXP_SQ_COS);
  ASSERT_TRUE(ApplyParams(**row, msg, path, params).ok());
  EXPECT_EQ(params.As<controllers::ProposedParams>().nussbaum.b, 0.2);

  // song_huang's ν is constant: a decay rate means nothing there.
  auto song = controllers::FindController("song_huang");
  ASSERT_TRUE(song.ok());
  controllers::Params song_params = (*song)->defaults;
  v1::ProposedKnownParams known;
  known.mutable_nu()->set_c(2.0);
  EXPECT_EQ(ApplyParams(**song, known, base::FieldPath().Field("controller").Field("song_huang"),
                        song_params)
                .message(),
            "controller.song_huang.nu.c: applies only when nu.kind is exp, got constant");
}

TEST(ControllerProtoTest, TheExportLeavesOutWhatDoesNotApplySoItReplays) {
  auto song = controllers::FindController("song_huang");
  ASSERT_TRUE(song.ok());
  const v1::Controller exported = ControllerToProto({"song_huang", (*song)->defaults});
  EXPECT_TRUE(exported.song_huang().nu().has_nu0());
  EXPECT_FALSE(exported.song_huang().nu().has_c());
  controllers::Params replayed = (*song)->defaults;
  EXPECT_TRUE(ApplyParams(**song, exported.song_huang(), base::FieldPath(), replayed).ok());
}

TEST(ControllerProtoTest, LongExpressionsAreRefusedNamingTheEntry) {
  auto row = controllers::FindController("open_loop");
  ASSERT_TRUE(row.ok());
  controllers::Params params = (*row)->defaults;
  v1::OpenLoopParams msg;
  msg.add_torques("0");
  msg.add_torques(std::string(kMaxExpressionBytes + 1, '1'));
  const absl::Status s = ApplyParams(
      **row, msg, base::FieldPath().Field("controller").Field("open_loop"), params);
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(s.message()),
              HasSubstr("controller.open_loop.torques[1]: must be <= 4096 bytes"));
}

TEST(ControllerProtoTest, DescriptionsCarryEachPresetsTuning) {
  const v1::ListControllersResponse library = DescribeControllers("");
  const v1::ListControllersResponse mimo = DescribeControllers("paper-mimo2");
  ASSERT_EQ(library.controllers_size(), static_cast<int>(controllers::Controllers().size()));
  for (const v1::ControllerInfo& c : mimo.controllers()) {
    if (c.name() != "proposed") continue;
    for (const v1::ParamInfo& p : c.params()) {
      if (p.name() == "lambda1") EXPECT_EQ(p.default_value(), "10");
      if (p.name() == "core.kind") {
        EXPECT_EQ(p.default_value(), "mimo");
        EXPECT_EQ(p.bounds(), "robot, mimo");
      }
      if (p.name() == "k") EXPECT_EQ(p.bounds(), "> 0");
    }
  }
}

}  // namespace
}  // namespace armbench::config
