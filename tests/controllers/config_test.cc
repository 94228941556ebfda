#include "controllers/config.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace armbench::controllers::config_test {
namespace {

TEST(ConfigTest, ControllerNamesRoundTripAndAreDistinct) {
  std::set<std::string> names;
  for (ControllerKind kind : kAllControllers) {
    const std::string_view name = ControllerName(kind);
    names.emplace(name);
    auto parsed = ParseControllerKind(name);
    ASSERT_TRUE(parsed.ok()) << name;
    EXPECT_EQ(*parsed, kind);
  }
  EXPECT_EQ(names, (std::set<std::string>{"proposed", "proposed_known", "song_huang", "pd",
                                          "computed_torque", "open_loop"}));
}

TEST(ConfigTest, UnknownControllerNameIsRefusedListingTheKnownOnes) {
  auto bad = ParseControllerKind("lqr");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.status().message(),
            "unknown controller \"lqr\"; known: proposed, proposed_known, song_huang, pd, "
            "computed_torque, open_loop");
  EXPECT_FALSE(ParseControllerKind("").ok());
  EXPECT_FALSE(ParseControllerKind("Proposed").ok());
}

TEST(ConfigTest, DefaultSetUsesSongHuangDefaultsAndValidates) {
  const ControllerSet set;
  EXPECT_EQ(set.song_huang.nu.kind, NuKind::kConstant);
  EXPECT_FALSE(set.song_huang.core.include_s_term);
  EXPECT_TRUE(set.proposed_known.core.include_s_term);
  EXPECT_EQ(set.proposed_known.nu.kind, NuKind::kExp);
  EXPECT_TRUE(Validate(set.proposed).ok());
  EXPECT_TRUE(Validate(set.proposed_known).ok());
  EXPECT_TRUE(Validate(set.song_huang).ok());
  EXPECT_TRUE(Validate(set.pd).ok());
  EXPECT_TRUE(Validate(set.computed_torque).ok());
  EXPECT_TRUE(set.open_loop.torque.empty());
}

}  // namespace
}  // namespace armbench::controllers::config_test
