// The step-size study on the presets, shortened to 1 s (the arm's proposed law diverges at
// t ≈ 0.04 s from dt = 1e-4 up, in its start-up transient, so 1 s shows the bound; the tail
// error is then measured over [0.75, 1] s). The bounds of docs/choices.md were measured with an
// absolute tolerance of 1e-3 rad, which passes every run that completes near the reference's
// 5e-4 rad: they are the divergence bounds. The default, 10% of the reference, finds where the
// step changes the tail error by a tenth (2.55e-5 for proposed; its tail error falls with dt).
#include "sim/stability.h"

#include <gtest/gtest.h>

#include "scenarios/presets.h"

namespace armbench::sim {
namespace {


scenarios::Scenario Arm3(std::string_view controller, double duration) {
  auto scenario = scenarios::FindPreset("paper-arm3");
  EXPECT_TRUE(scenario.ok());
  auto tuned = scenarios::TunedController(controller, scenario->name);
  EXPECT_TRUE(tuned.ok()) << tuned.status();
  scenario->controller = *tuned;
  scenario->options.duration = duration;
  return *scenario;
}

// docs/choices.md: paper-arm3 proposed diverges at dt = 1e-4 and completes at 5e-5.
// The divergence bound: within 1e-3 rad of the reference, every completed run passes.
StabilityBracket Absolute() {
  StabilityBracket b;
  b.tolerance = 1e-3;
  b.relative_tolerance = false;
  return b;
}

TEST(Stability, FindsTheArmsStepBoundBetween5e5And1e4) {
  StabilityBracket b = Absolute();
  b.low = 1e-5;
  b.high = 2e-4;
  b.resolution = 0.2;
  const StabilityOutcome out = RunStabilityStudy(Arm3("proposed", 1.0), b);
  ASSERT_TRUE(out.largest_passing && out.smallest_failing && out.reference_metric) << out.note;
  EXPECT_GE(*out.largest_passing, 5e-5) << out.note;
  EXPECT_LE(*out.smallest_failing, 1e-4) << out.note;
  EXPECT_LE(*out.smallest_failing / *out.largest_passing, 1.2 + 1e-9);
  // The points are sorted, the reference first, and the failing ones diverged at the step.
  ASSERT_GE(out.points.size(), 3u);
  EXPECT_DOUBLE_EQ(out.points.front().value, 1e-5);
  for (std::size_t i = 1; i < out.points.size(); ++i) {
    EXPECT_LT(out.points[i - 1].value, out.points[i].value);
    if (out.points[i].value >= *out.smallest_failing) {
      EXPECT_EQ(out.points[i].reason, EndReason::kDiverged);
      EXPECT_EQ(out.points[i].cause, DivergenceCause::kStep) << out.points[i].detail;
    }
  }
}

// The known-direction laws do not care: the whole bracket passes.
TEST(Stability, TheKnownDirectionLawPassesTheWholeBracket) {
  StabilityBracket b;
  b.low = 1e-5;
  b.high = 1e-4;
  const StabilityOutcome out = RunStabilityStudy(Arm3("proposed_known", 1.0), b);
  ASSERT_TRUE(out.largest_passing.has_value()) << out.note;
  EXPECT_DOUBLE_EQ(*out.largest_passing, 1e-4);
  EXPECT_FALSE(out.smallest_failing.has_value());
  EXPECT_EQ(out.points.size(), 2u);  // the reference and the top
}

// The control period at dt = 1e-5: a hold of 1e-4 diverges, 2e-5 completes.
TEST(Stability, FindsTheArmsControlPeriodBound) {
  StabilityBracket b = Absolute();
  b.variable = StabilityVariable::kControlPeriod;
  b.low = 1e-5;
  b.high = 1e-4;
  b.resolution = 0.3;
  const StabilityOutcome out = RunStabilityStudy(Arm3("proposed", 1.0), b);
  ASSERT_TRUE(out.largest_passing && out.smallest_failing) << out.note;
  EXPECT_GE(*out.largest_passing, 2e-5) << out.note;
  EXPECT_LE(*out.smallest_failing, 1e-4) << out.note;
  for (const StabilityPoint& p : out.points) {
    if (p.reason == EndReason::kDiverged) {
      EXPECT_EQ(p.cause, DivergenceCause::kHold) << p.detail;
    }
  }
}

// A relative tolerance is a fraction of |reference| (the default, 10%), an absolute one an
// amount in the metric's unit.
TEST(Stability, TheAllowedDeviationIsAFractionOfTheReferenceOrAnAmount) {
  StabilityBracket b;
  EXPECT_TRUE(b.relative_tolerance);
  EXPECT_DOUBLE_EQ(AllowedDeviation(b, -0.5), 0.05);
  EXPECT_EQ(ToleranceText(b), "10% of");
  b.relative_tolerance = false;
  b.tolerance = 1e-3;
  EXPECT_DOUBLE_EQ(AllowedDeviation(b, -0.5), 1e-3);
  EXPECT_EQ(ToleranceText(b), "0.001 of");
}

TEST(Stability, BadBracketsNameTheField) {
  const scenarios::Scenario s = Arm3("proposed", 1.0);
  StabilityBracket b;
  b.low = 0;
  EXPECT_EQ(ValidateBracket(b, s, "dt.").message(), "dt.low: must be > 0 and finite, got 0");
  b.low = 1e-4;
  b.high = 1e-5;
  EXPECT_EQ(ValidateBracket(b, s, "dt.").message(),
            "dt.high: must be > low = 1e-04 and finite, got 1e-05");
  b.high = 2;
  EXPECT_EQ(ValidateBracket(b, s, "dt.").message(),
            "dt.high: must be <= options.duration = 1, got 2");
  b.high = 1.0000001;  // in full: six digits printed "got 1", the bound's own value
  EXPECT_EQ(ValidateBracket(b, s, "dt.").message(),
            "dt.high: must be <= options.duration = 1, got 1.0000001");
  b.high = 1e-3;
  b.tolerance = -1;
  EXPECT_EQ(ValidateBracket(b, s, "dt.").message(),
            "relative_tolerance: must be > 0 and finite, got -1");
  b.relative_tolerance = false;
  EXPECT_EQ(ValidateBracket(b, s, "dt.").message(), "tolerance: must be > 0 and finite, got -1");
  b.tolerance = 1e-3;
  b.metric = "speed";
  EXPECT_NE(ValidateBracket(b, s, "dt.").message().find("metric: must be a metric"),
            std::string::npos);
  b.metric = "max_abs_e_tail";
  b.variable = StabilityVariable::kControlPeriod;
  b.low = 1e-6;
  EXPECT_NE(ValidateBracket(b, s, "control_period.").message().find("control_period.low: must be >= options.dt"),
            std::string::npos);
}

}  // namespace
}  // namespace armbench::sim
