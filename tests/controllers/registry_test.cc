#include "controllers/registry.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "absl/strings/str_cat.h"
#include "controllers/proposed_known.h"
#include "tests/controllers/law_check.h"

namespace armbench::controllers::registry_test {
namespace {

using ::testing::HasSubstr;

using testing::Context;
using testing::UnitArm;

TEST(RegistryTest, NamesAreDistinctSnakeCaseAndFoundByName) {
  std::set<std::string> names;
  for (const ControllerRow& row : Controllers()) {
    EXPECT_TRUE(names.insert(row.name).second) << row.name;
    EXPECT_FALSE(row.doc.empty()) << row.name;
    EXPECT_EQ(row.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_"),
              std::string::npos);
    auto found = FindController(row.name);
    ASSERT_TRUE(found.ok()) << row.name;
    EXPECT_EQ(*found, &row);
  }
  EXPECT_EQ(DefaultController().name, Controllers().front().name);
}

TEST(RegistryTest, UnknownNameIsRefusedListingEveryRow) {
  auto bad = FindController("lqr", base::FieldPath().Field("controller"));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.status().message()),
              HasSubstr("controller: unknown controller \"lqr\"; known: "));
  for (const ControllerRow& row : Controllers()) {
    EXPECT_THAT(std::string(bad.status().message()), HasSubstr(row.name));
  }
  EXPECT_FALSE(FindController("").ok());
  EXPECT_FALSE(FindController("Proposed").ok());
}

// (Each preset's tunings: tests/scenarios/presets_test.cc.)
TEST(RegistryTest, EveryDefaultBuildsAndRuns) {
  for (const ControllerRow& row : Controllers()) testing::ExpectBuildsAndRuns(row, row.defaults);
}

// The schema's bound of every real parameter is the bound the law enforces, with the message
// of base/check.h under the path the factory was given.
TEST(RegistryTest, EverySchemaBoundIsTheLawsOwnCheck) {
  const UnitArm arm(2);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  int checked = 0;
  for (const ControllerRow& row : Controllers()) {
    for (const ParamField& field : row.params) {
      if (field.type != ParamType::kDouble) continue;
      const std::string path = absl::StrCat("controller.", row.name, ".", field.path);
      std::vector<std::pair<double, std::string>> bad = {{nan, "must be finite, got nan"}};
      if (field.bound == base::Bound::kPositive) {
        bad.emplace_back(0.0, "must be > 0, got 0");
        bad.emplace_back(-1.0, "must be > 0, got -1");
      } else if (field.bound == base::Bound::kNonNegative) {
        bad.emplace_back(-1.0, "must be >= 0, got -1");
      }
      for (const auto& [value, message] : bad) {
        Params p = row.defaults;
        ASSERT_TRUE(field.set(p, value, {}).ok());
        auto c = row.create(p, Context(row, &arm));
        ASSERT_FALSE(c.ok()) << path << " = " << value;
        EXPECT_EQ(c.status().message(), absl::StrCat(path, ": ", message));
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 0);
}

TEST(RegistryTest, FieldsReadBackWhatTheySet) {
  for (const ControllerRow& row : Controllers()) {
    for (const ParamField& field : row.params) {
      Params p = row.defaults;
      ParamValue value;
      switch (field.type) {
        case ParamType::kDouble: value = 12.5; break;
        case ParamType::kBool: value = !std::get<bool>(field.get(p)); break;
        case ParamType::kChoice: value = field.choices.back(); break;
        case ParamType::kExpressionList: value = std::vector<std::string>{"t", "2*t"}; break;
      }
      ASSERT_TRUE(field.set(p, value, {}).ok()) << row.name << "." << field.path;
      EXPECT_EQ(field.get(p), value) << row.name << "." << field.path;
      EXPECT_FALSE(field.doc.empty());
      EXPECT_FALSE(field.BoundText().empty());
    }
  }
}

TEST(RegistryTest, AnUnknownChoiceIsRefusedListingTheChoices) {
  auto row = FindController("proposed");
  ASSERT_TRUE(row.ok());
  for (const ParamField& field : (*row)->params) {
    if (field.path != "nussbaum.kind") continue;
    Params p = (*row)->defaults;
    const absl::Status s = field.set(p, std::string("sinc"), base::FieldPath().Field("x"));
    EXPECT_EQ(s.message(),
              "x: must be one of exp_sq_cos, zeta2_sin, exp_sin, exp_sq_sin, got \"sinc\"");
  }
}

TEST(RegistryTest, SongHuangIsTheKnownDirectionLawWithItsOwnDefaults) {
  auto known = FindController("proposed_known");
  auto song_huang = FindController("song_huang");
  ASSERT_TRUE(known.ok() && song_huang.ok());
  const auto& sh = (*song_huang)->defaults.As<ProposedKnownParams>();
  const auto& pk = (*known)->defaults.As<ProposedKnownParams>();
  EXPECT_EQ(sh.nu.kind, NuKind::kConstant);
  EXPECT_FALSE(sh.core.include_s_term);
  EXPECT_EQ(pk.nu.kind, NuKind::kExp);
  EXPECT_TRUE(pk.core.include_s_term);
  ASSERT_EQ((*known)->params.size(), (*song_huang)->params.size());
  for (std::size_t i = 0; i < (*known)->params.size(); ++i) {
    EXPECT_EQ((*known)->params[i].path, (*song_huang)->params[i].path);
  }
}

// A law that needs the nominal model refuses a plant without one, naming itself; the others
// build. (computed_torque and sliding_mode need it.)
TEST(RegistryTest, AModelBasedLawRefusesAPlantWithoutAModelByName) {
  int refused = 0;
  for (const ControllerRow& row : Controllers()) {
    const LawContext no_model{2, nullptr, nullptr,
                              base::FieldPath().Field("controller").Field(row.name)};
    auto c = row.create(row.defaults, no_model);
    if (c.ok()) continue;
    ++refused;
    EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(c.status().message()),
                HasSubstr(absl::StrCat("controller.", row.name, ": needs")));
  }
  EXPECT_GE(refused, 1);
}

TEST(RegistryTest, OpenLoopChecksTheTorqueCountBeforeCompiling) {
  auto row = FindController("open_loop");
  ASSERT_TRUE(row.ok());
  Params p = (*row)->defaults;
  p.As<OpenLoopParams>().torques = {"t"};
  const UnitArm arm(2);
  auto c = (*row)->create(p, Context(**row, &arm));
  EXPECT_EQ(c.status().message(),
            "controller.open_loop.torques: must have 2 entries (one per joint), got 1");
}

}  // namespace
}  // namespace armbench::controllers::registry_test
