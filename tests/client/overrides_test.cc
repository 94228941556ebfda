#include "client/overrides.h"

#include <gtest/gtest.h>

namespace armbench::client {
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

}  // namespace
}  // namespace armbench::client
