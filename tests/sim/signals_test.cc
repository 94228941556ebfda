#include "sim/signals.h"

#include <gtest/gtest.h>

#include <set>

namespace armbench::sim {
namespace {

using controllers::Dimension;
using controllers::StateInfo;
using controllers::StateKind;

const scenes::PlantUnits kArm{"rad", "N·m"};
const scenes::PlantUnits kDimensionless{"", ""};

TEST(FormatUnit, ComposesThePlantsUnitsWithPowers) {
  EXPECT_EQ(FormatUnit({}, kArm), "");
  EXPECT_EQ(FormatUnit({.position = 1}, kArm), "rad");
  EXPECT_EQ(FormatUnit({.position = 1, .time = -1}, kArm), "rad/s");
  EXPECT_EQ(FormatUnit({.position = 1, .time = -2}, kArm), "rad/s²");
  EXPECT_EQ(FormatUnit({.position = 2, .time = 1}, kArm), "rad²·s");
  EXPECT_EQ(FormatUnit({.input = 2, .time = 1}, kArm), "N²·m²·s");  // each factor squared
  EXPECT_EQ(FormatUnit({.input = 1, .time = -1}, kArm), "N·m/s");
  EXPECT_EQ(FormatUnit({.position = -1, .input = 1}, kArm), "N·m/rad");
  EXPECT_EQ(FormatUnit({.position = -1, .input = 1, .time = 1}, kArm), "N·m·s/rad");
  EXPECT_EQ(FormatUnit({.position = -1, .time = -1}, kArm), "1/(rad·s)");
  EXPECT_EQ(FormatUnit({.time = 7}, kArm), "s^7");
}

TEST(FormatUnit, AParenthesisedUnitOfJointsOfTwoKindsIsOneFactor) {
  const scenes::PlantUnits mixed{"(rad|m)", "(N·m|N)"};
  EXPECT_EQ(FormatUnit({.position = 1, .time = -1}, mixed), "(rad|m)/s");
  EXPECT_EQ(FormatUnit({.input = 2, .time = 1}, mixed), "(N·m|N)²·s");
  EXPECT_EQ(FormatUnit({.position = -1, .input = 1}, mixed), "(N·m|N)/(rad|m)");
}

TEST(FormatUnit, ADimensionlessPlantLeavesOnlySeconds) {
  EXPECT_EQ(FormatUnit({.position = 1}, kDimensionless), "");
  EXPECT_EQ(FormatUnit({.input = 1}, kDimensionless), "");
  EXPECT_EQ(FormatUnit({.position = 1, .time = 1}, kDimensionless), "s");
  EXPECT_EQ(FormatUnit({.position = 1, .time = -1}, kDimensionless), "1/s");
}

TEST(FormatUnit, MergesABaseTheQuantitiesShare) {
  // A prismatic joint: position m, force N; u·q is then N·m².
  EXPECT_EQ(FormatUnit({.position = 1, .input = 1}, {"m", "N·m"}), "m²·N");
  EXPECT_EQ(FormatUnit({.position = -1, .input = 1}, {"m", "N·m"}), "N");
}

TEST(RunSignals, TheLoopsTableThenTheControllersDeclaration) {
  constexpr StateInfo kStates[] = {
      {"s", controllers::Width::kPerJoint, {.position = 1, .time = -1}, StateKind::kDerived, "s"},
      {"zeta", controllers::Width::kScalar, {}, StateKind::kAdaptive, "ζ"},
  };
  const std::vector<SignalInfo> signals = RunSignals(3, kArm, kStates);
  ASSERT_EQ(signals.size(), std::size(kLoopSignals) + 2);
  std::set<std::string> names;
  for (std::size_t i = 0; i < std::size(kLoopSignals); ++i) {
    EXPECT_EQ(signals[i].name, kLoopSignals[i].name);
    EXPECT_EQ(signals[i].source, SignalSource::kLoop);
    EXPECT_FALSE(signals[i].doc.empty());
    names.insert(signals[i].name);
  }
  EXPECT_EQ(names.size(), std::size(kLoopSignals));  // unique
  EXPECT_EQ(signals[0].name, "t");
  EXPECT_EQ(signals[0].width, 1);
  EXPECT_EQ(signals[0].unit, "s");
  const auto find = [&](std::string_view name) -> const SignalInfo& {
    for (const SignalInfo& s : signals) {
      if (s.name == name) return s;
    }
    ADD_FAILURE() << name;
    return signals.front();
  };
  EXPECT_EQ(find("q").width, 3);
  EXPECT_EQ(find("q").unit, "rad");
  EXPECT_EQ(find("dq").unit, "rad/s");
  EXPECT_EQ(find("u_a").unit, "N·m");
  EXPECT_EQ(find("rho").unit, "");
  const SignalInfo& s = signals[signals.size() - 2];
  EXPECT_EQ(s.name, "s");
  EXPECT_EQ(s.width, 3);
  EXPECT_EQ(s.unit, "rad/s");
  EXPECT_EQ(s.source, SignalSource::kController);
  EXPECT_EQ(signals.back().name, "zeta");
  EXPECT_EQ(signals.back().width, 1);
  EXPECT_EQ(SampleWidth(signals), 1 + 11 * 3 + 3 + 1);  // t, 11 loop vectors, s, zeta
  EXPECT_EQ(RunSignals(3, kDimensionless, kStates)[1].unit, "");
}

}  // namespace
}  // namespace armbench::sim
