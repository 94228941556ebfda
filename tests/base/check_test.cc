#include "base/check.h"

#include <gtest/gtest.h>

#include <limits>

namespace armbench::base {
namespace {

const FieldPath kK = FieldPath().Field("controller").Field("proposed").Field("k");
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(CheckTest, OneMessagePerBound) {
  EXPECT_EQ(Check::Positive(kK, -1).message(), "controller.proposed.k: must be > 0, got -1");
  EXPECT_EQ(Check::Positive(kK, 0).message(), "controller.proposed.k: must be > 0, got 0");
  EXPECT_EQ(Check::NonNegative(kK, -0.5).message(),
            "controller.proposed.k: must be >= 0, got -0.5");
  EXPECT_EQ(Check::AtLeast(FieldPath().Field("decimation"), 0, 1).message(),
            "decimation: must be >= 1, got 0");
  EXPECT_EQ(Check::Greater(FieldPath().Field("t_end"), 2, "t_start", 3).message(),
            "t_end: must be > t_start = 3, got 2");
  EXPECT_EQ(Check::Count(FieldPath().Field("q0"), 2, 3, "one per joint").message(),
            "q0: must have 3 entries (one per joint), got 2");
  EXPECT_EQ(Check::Count(FieldPath().Field("q0"), 2, 1).message(),
            "q0: must have 1 entry, got 2");
  for (const absl::Status& s : {Check::Positive(kK, -1), Check::Finite(kK, kNaN),
                                Check::Invalid(kK, "x")}) {
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  }
}

// A bound prints with the digits that tell it from the value that broke it (six digits would
// print "t_start = 1, got 1").
TEST(CheckTest, ABoundAndTheValueThatBrokeItNeverPrintAlike) {
  EXPECT_EQ(Check::Greater(FieldPath().Field("t_end"), 1.00000005, "t_start", 1.0000001).message(),
            "t_end: must be > t_start = 1.0000001, got 1.00000005");
  EXPECT_EQ(Check::Positive(kK, -1e-300).message(),
            "controller.proposed.k: must be > 0, got -1e-300");
}

TEST(CheckTest, NotFiniteAlwaysSaysFiniteWhateverTheBound) {
  for (Bound bound : {Bound::kFinite, Bound::kPositive, Bound::kNonNegative}) {
    EXPECT_EQ(Check::Satisfies(kK, kNaN, bound).message(),
              "controller.proposed.k: must be finite, got nan");
    EXPECT_EQ(Check::Satisfies(kK, kInf, bound).message(),
              "controller.proposed.k: must be finite, got inf");
    EXPECT_EQ(Check::Satisfies(kK, -kInf, bound).message(),
              "controller.proposed.k: must be finite, got -inf");
  }
  EXPECT_EQ(Check::Greater(kK, kNaN, "t_start", 0).message(),
            "controller.proposed.k: must be finite, got nan");
}

TEST(CheckTest, ValuesWithinTheBoundPass) {
  EXPECT_TRUE(Check::Positive(kK, 1e-300).ok());
  EXPECT_TRUE(Check::NonNegative(kK, 0).ok());
  EXPECT_TRUE(Check::Finite(kK, -1e300).ok());
  EXPECT_TRUE(Check::AtLeast(kK, 1, 1).ok());
  EXPECT_TRUE(Check::Greater(kK, kInf, "t_start", 0).ok());  // t_end = forever
  EXPECT_TRUE(Check::Count(kK, 3, 3).ok());
}

TEST(CheckTest, TheBoundTextIsTheMessagesText) {
  EXPECT_EQ(BoundText(Bound::kPositive), "> 0");
  EXPECT_EQ(BoundText(Bound::kNonNegative), ">= 0");
  EXPECT_EQ(BoundText(Bound::kFinite), "finite");
}

}  // namespace
}  // namespace armbench::base
