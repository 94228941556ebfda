#include "config/overrides.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace armbench::config {
namespace {

YAML::Node Apply(const std::string& yaml, const std::vector<std::string>& flags,
                 absl::Status* status, const YAML::Node& base = YAML::Node()) {
  YAML::Node root = yaml.empty() ? YAML::Node() : YAML::Load(yaml);
  *status = absl::OkStatus();
  for (const std::string& flag : flags) {
    auto set = ParseSetOverride(flag);
    if (!set.ok()) {
      *status = set.status();
      return root;
    }
    *status = ApplySetOverride(root, *set, base);
    if (!status->ok()) return root;
  }
  return root;
}

TEST(SetOverride, ParsesDottedAndBracketedPaths) {
  auto set = ParseSetOverride("faults.actuators[1].segments.0.rho=0.9+0.1*sin(t)");
  ASSERT_TRUE(set.ok());
  EXPECT_EQ(set->path, (std::vector<std::string>{"faults", "actuators", "1", "segments", "0", "rho"}));
  EXPECT_EQ(set->value.Scalar(), "0.9+0.1*sin(t)");
  EXPECT_FALSE(ParseSetOverride("no-equals-sign").ok());
  EXPECT_FALSE(ParseSetOverride("=5").ok());
  EXPECT_FALSE(ParseSetOverride("a..b=5").ok());
}

TEST(SetOverride, CreatesMappingsAndReplacesValues) {
  absl::Status status;
  const YAML::Node root = Apply("controller: {proposed: {k: 1, lambda1: 2}}",
                                {"controller.proposed.k=50", "options.duration=5",
                                 "scene.q0=[0.1, 0.2]"},
                                &status);
  ASSERT_TRUE(status.ok()) << status;
  EXPECT_EQ(root["controller"]["proposed"]["k"].as<double>(), 50);
  EXPECT_EQ(root["controller"]["proposed"]["lambda1"].as<double>(), 2);
  EXPECT_EQ(root["options"]["duration"].as<double>(), 5);
  EXPECT_EQ(root["scene"]["q0"].size(), 2u);
}

TEST(SetOverride, AnEmptyValueRemovesTheField) {
  absl::Status status;
  const YAML::Node root = Apply("preset: paper-arm3\noptions: {dt: 1}", {"preset="}, &status);
  ASSERT_TRUE(status.ok());
  EXPECT_FALSE(root["preset"].IsDefined());
  EXPECT_TRUE(root["options"].IsDefined());
}

TEST(SetOverride, AListIndexAddressesAnElementOrAppendsOne) {
  absl::Status status;
  YAML::Node root = Apply("scene: {q0: [1, 2]}", {"scene.q0.1=5", "scene.q0.2=7"}, &status);
  ASSERT_TRUE(status.ok()) << status;
  EXPECT_EQ(root["scene"]["q0"][1].as<double>(), 5);
  EXPECT_EQ(root["scene"]["q0"][2].as<double>(), 7);
  Apply("scene: {q0: [1, 2]}", {"scene.q0.5=1"}, &status);
  EXPECT_NE(status.message().find("index 5 is out of range"), std::string::npos) << status;
  Apply("options: {dt: 1}", {"options.dt.x=1"}, &status);
  EXPECT_NE(status.message().find("options.dt is a value"), std::string::npos) << status;
}

TEST(SetOverride, AListThePresetHoldsStartsAsThePresetsList) {
  const YAML::Node base = YAML::Load(
      "faults: {actuators: [{segments: [{rho: a}]}, {segments: [{rho: b}, {rho: c}]}]}");
  absl::Status status;
  const YAML::Node root =
      Apply("preset: p", {"faults.actuators.1.segments.1.rho=0.5"}, &status, base);
  ASSERT_TRUE(status.ok()) << status;
  ASSERT_EQ(root["faults"]["actuators"].size(), 2u);
  EXPECT_EQ(root["faults"]["actuators"][0]["segments"][0]["rho"].Scalar(), "a");
  EXPECT_EQ(root["faults"]["actuators"][1]["segments"][0]["rho"].Scalar(), "b");
  EXPECT_EQ(root["faults"]["actuators"][1]["segments"][1]["rho"].Scalar(), "0.5");
  // The preset's tree itself is untouched.
  EXPECT_EQ(base["faults"]["actuators"][1]["segments"][1]["rho"].Scalar(), "c");
}

// Found by the scenario-file fuzzer: a path through a key the preset lacks, two levels deep,
// threw yaml-cpp's InvalidNode (the CLI printed "internal error: invalid node").
TEST(SetOverride, APathThroughAKeyThePresetLacksIsSetNotThrown) {
  const YAML::Node base = YAML::Load("controller: {proposed: {k: 1}}\nfaults: {polarity: x}");
  absl::Status status;
  YAML::Node root;
  ASSERT_NO_THROW(root = Apply("preset: p", {"controller.proposed.nope.x=1"}, &status, base));
  ASSERT_TRUE(status.ok()) << status;
  EXPECT_EQ(root["controller"]["proposed"]["nope"]["x"].Scalar(), "1");
  ASSERT_NO_THROW(root = Apply("preset: p", {"faults.actuators.1.segments.0.rho=0.5"}, &status,
                               base));
  // The preset has no actuators list: index 1 is past the end of a new one, a clean error.
  EXPECT_NE(status.message().find("index 1 is out of range (faults.actuators has 0 elements)"),
            std::string::npos)
      << status;
}

// The request's `set` field, as the server applies it.

TEST(ApplySets, OverridesTheRequestInOrderAndClearsTheEntries) {
  v1::SimulateRequest request;
  request.set_preset("paper-arm3");
  request.mutable_options()->set_duration(3);
  request.add_set("controller.proposed.k=50");
  request.add_set("options.duration=0.5");
  request.add_set("faults.polarity=negative");
  request.add_set("scene.q0=[0.1, 0.2, 0.3]");
  ASSERT_TRUE(ApplySets(&request).ok());
  EXPECT_EQ(request.set_size(), 0);
  EXPECT_EQ(request.preset(), "paper-arm3");
  EXPECT_EQ(request.controller().proposed().k(), 50);
  EXPECT_EQ(request.options().duration(), 0.5);
  EXPECT_EQ(request.faults().polarity(), v1::POLARITY_NEGATIVE);
  EXPECT_EQ(request.scene().q0_size(), 3);
  EXPECT_EQ(request.scene().q0(2), 0.3);
}

TEST(ApplySets, AnOverrideOfAnotherLawThanTheOneBeingRunIsRefused) {
  // paper-arm3 runs the proposed law (its preset's): controller.pd.kp would switch it to pd.
  v1::SimulateRequest preset_law;
  preset_law.set_preset("paper-arm3");
  preset_law.add_set("controller.pd.kp=5");
  absl::Status status = ApplySets(&preset_law);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(status.message()),
              ::testing::StartsWith("set[0]: controller.pd.kp: the request runs controller "
                                    "'proposed', not 'pd'; to run pd, choose it"))
      << status;

  // The request's own law wins over its preset's, for the check as for the run.
  v1::SimulateRequest own_law;
  own_law.set_preset("paper-arm3");
  own_law.mutable_controller()->mutable_pd();
  own_law.add_set("controller.pd.kp=5");
  ASSERT_TRUE(ApplySets(&own_law).ok());
  EXPECT_EQ(own_law.controller().pd().kp(), 5);
  own_law.add_set("controller.proposed.k=50");
  status = ApplySets(&own_law);
  EXPECT_THAT(std::string(status.message()),
              ::testing::StartsWith("set[0]: controller.proposed.k: the request runs controller "
                                    "'pd', not 'proposed'"))
      << status;

  // A request naming no law at all (no preset, no controller): the override chooses it.
  v1::SimulateRequest no_law;
  no_law.add_set("controller.pd.kp=5");
  ASSERT_TRUE(ApplySets(&no_law).ok());
  EXPECT_EQ(no_law.controller().pd().kp(), 5);
}

TEST(ApplySets, APathIntoAPresetsListStartsFromThePresetsList) {
  v1::SimulateRequest request;
  request.set_preset("paper-arm3");
  request.add_set("faults.actuators[1].segments.0.rho=0.5");
  ASSERT_TRUE(ApplySets(&request).ok());
  // paper-arm3 gives every one of its 3 actuators a profile: only the addressed one changed.
  ASSERT_EQ(request.faults().actuators_size(), 3);
  EXPECT_EQ(request.faults().actuators(1).segments(0).rho(), "0.5");
  EXPECT_NE(request.faults().actuators(0).segments(0).rho(), "0.5");
}

// The preset's lists an index starts from are the preset the entries have chosen so far: after
// a `preset=`, the new one's (the first entry reads paper-mimo2's q0, the last paper-arm3's
// actuators).
TEST(ApplySets, AListIndexAfterAPresetEntryStartsFromThatPresetsList) {
  v1::SimulateRequest request;
  request.set_preset("paper-mimo2");
  request.add_set("scene.q0[1]=0.5");
  request.add_set("preset=paper-arm3");
  request.add_set("faults.actuators[2].segments.0.rho=0.25");
  ASSERT_TRUE(ApplySets(&request).ok());
  EXPECT_EQ(request.preset(), "paper-arm3");
  v1::SimulateRequest arm3;
  arm3.set_preset("paper-arm3");
  arm3.add_set("faults.actuators[2].segments.0.rho=0.25");
  ASSERT_TRUE(ApplySets(&arm3).ok());
  ASSERT_EQ(request.faults().actuators_size(), 3);  // paper-arm3's three, not mimo2's two + one
  EXPECT_EQ(request.faults().actuators(2).segments(0).rho(), "0.25");
  EXPECT_EQ(request.faults().DebugString(), arm3.faults().DebugString());
}

TEST(ApplySets, ErrorsNameTheEntryAndThePath) {
  const auto error = [](std::vector<std::string> sets) {
    v1::SimulateRequest request;
    request.set_preset("paper-arm3");
    for (const std::string& s : sets) request.add_set(s);
    const absl::Status status = ApplySets(&request);
    EXPECT_TRUE(absl::IsInvalidArgument(status)) << status;
    return std::string(status.message());
  };
  EXPECT_THAT(error({"options.duration=1", "options.durration=1"}),
              ::testing::StartsWith("set[1]: options.durration: no such field in "
                                    "armbench.v1.RunOptions"));
  EXPECT_THAT(error({"options.duration=abc"}),
              ::testing::StartsWith("set[0]: options.duration: expected a number, got 'abc'"));
  EXPECT_THAT(error({"no-equals"}), ::testing::StartsWith("set[0]: expected PATH=VALUE"));
  EXPECT_THAT(error({"options.duration.x=1"}),
              ::testing::StartsWith("set[0]: options.duration: expected a number, got a "
                                    "mapping"));
}

TEST(ApplySets, RefusesMoreEntriesThanTheServerLimit) {
  v1::SimulateRequest request;
  for (int i = 0; i <= kMaxSetEntries; ++i) request.add_set("options.duration=1");
  const absl::Status status = ApplySets(&request);
  EXPECT_TRUE(absl::IsResourceExhausted(status)) << status;
  EXPECT_THAT(std::string(status.message()),
              ::testing::HasSubstr("set: must have <= 64 entries (server limit), got 65"));
}

TEST(ApplySets, InACompareAControllerPathReachesTheRunsComparingIt) {
  v1::CompareRequest request;
  request.set_preset("paper-mimo2");
  request.add_runs()->mutable_controller()->mutable_proposed();
  request.add_runs()->mutable_controller()->mutable_song_huang()->set_lambda1(10);
  request.add_set("controller.song_huang.k=7");
  request.add_set("runs.0.controller.proposed.k=50");
  ASSERT_TRUE(ApplySets(&request).ok());
  EXPECT_EQ(request.runs(0).controller().proposed().k(), 50);
  EXPECT_FALSE(request.runs(0).controller().proposed().has_lambda1());
  EXPECT_EQ(request.runs(1).controller().song_huang().k(), 7);
  EXPECT_EQ(request.runs(1).controller().song_huang().lambda1(), 10);

  request.add_set("controller.pd.kp=1");
  const absl::Status status = ApplySets(&request);
  EXPECT_THAT(std::string(status.message()),
              ::testing::StartsWith("set[0]: controller.pd.kp: no compared run uses controller "
                                    "'pd'"));
}

// Found by the request fuzzer: each of these threw yaml-cpp's InvalidNode out of ApplySets (a
// key the request lacks, looked into).
TEST(ApplySets, ARequestLackingWhatAnEntryLooksForIsNotAnException) {
  v1::CompareRequest no_runs;
  no_runs.set_preset("no-such-preset");
  no_runs.add_set("controller.pd.kp=100");
  absl::Status status;
  ASSERT_NO_THROW(status = ApplySets(&no_runs));
  EXPECT_THAT(std::string(status.message()),
              ::testing::StartsWith("set[0]: controller.pd.kp: no compared run uses controller "
                                    "'pd'"));

  v1::CompareRequest a_run_without_controller;
  a_run_without_controller.set_preset("paper-mimo2");
  a_run_without_controller.add_runs()->set_label("a");
  a_run_without_controller.add_runs()->mutable_controller()->mutable_pd();
  a_run_without_controller.add_set("controller.pd.kp=100");
  ASSERT_NO_THROW(status = ApplySets(&a_run_without_controller));
  ASSERT_TRUE(status.ok()) << status;
  EXPECT_FALSE(a_run_without_controller.runs(0).has_controller());
  EXPECT_EQ(a_run_without_controller.runs(1).controller().pd().kp(), 100);

  // No preset to start the list from: index 0 appends to an empty one.
  v1::SimulateRequest no_preset;
  no_preset.add_set("faults.actuators.0.segments.0.rho=1");
  ASSERT_NO_THROW(status = ApplySets(&no_preset));
  ASSERT_TRUE(status.ok()) << status;
  ASSERT_EQ(no_preset.faults().actuators_size(), 1);
  EXPECT_EQ(no_preset.faults().actuators(0).segments(0).rho(), "1");
}

TEST(ApplySets, AppliesToAControlStart) {
  v1::ControlStart start;
  start.add_set("preset=paper-arm3");
  start.add_set("tick_timeout=2");
  ASSERT_TRUE(ApplySets(&start).ok());
  EXPECT_EQ(start.preset(), "paper-arm3");
  EXPECT_EQ(start.tick_timeout(), 2);
}

// A parameter is checked against the scenario the entries have made so far: after a `preset=`
// entry (a study's axis over presets), the new preset's parameters; a bound field stays refused.
TEST(ApplySets, AParameterIsCheckedAgainstThePresetTheEntriesChose) {
  v1::SimulateRequest r;
  r.set_preset("paper-arm3");
  r.add_set("preset=paper-arm3-payload");
  r.add_set("params.severity=2");
  ASSERT_TRUE(ApplySets(&r).ok());
  EXPECT_EQ(r.preset(), "paper-arm3-payload");
  EXPECT_EQ(r.params().at("severity"), 2.0);
  v1::SimulateRequest before;
  before.set_preset("paper-arm3");
  before.add_set("params.severity=2");
  before.add_set("preset=paper-arm3-payload");
  EXPECT_THAT(std::string(ApplySets(&before).message()),
              ::testing::HasSubstr("set[0]: params.severity: the scenario declares no parameter "
                                   "'severity' (declared: t_fault;"));
  v1::SimulateRequest bound;
  bound.set_preset("paper-arm3-payload");
  bound.add_set("scene.payloads.0.mass=3");
  EXPECT_THAT(std::string(ApplySets(&bound).message()),
              ::testing::HasSubstr("set[0]: scene.payloads.0.mass: the field is bound to "
                                   "'1.0*severity'"));
}

}  // namespace
}  // namespace armbench::config
