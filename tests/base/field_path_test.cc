#include "base/field_path.h"

#include <gtest/gtest.h>

namespace armbench::base {
namespace {

TEST(FieldPathTest, ComposesFieldsAndIndicesAsTheApiSpellsThem) {
  const FieldPath path =
      FieldPath().Field("faults").Field("actuators").Index(0).Field("segments").Index(1).Field(
          "rho");
  EXPECT_EQ(path.str(), "faults.actuators[0].segments[1].rho");
}

TEST(FieldPathTest, TheRootIsEmptyAndAFieldUnderItHasNoLeadingDot) {
  EXPECT_TRUE(FieldPath().empty());
  EXPECT_EQ(FieldPath().Field("k").str(), "k");
  EXPECT_EQ(FieldPath().Field("runs").Index(2).Field("controller").str(), "runs[2].controller");
}

TEST(FieldPathTest, ComposingLeavesTheBaseUnchanged) {
  const FieldPath base = FieldPath().Field("controller");
  const FieldPath k = base.Field("k");
  EXPECT_EQ(base.str(), "controller");
  EXPECT_EQ(k.str(), "controller.k");
  EXPECT_EQ(base.Field("proposed"), FieldPath().Field("controller").Field("proposed"));
}

}  // namespace
}  // namespace armbench::base
