// The stability command's pieces: the request it sends and its table (its figure:
// tests/client/figures/stability_figures_test.cc).
#include "client/stability.h"

#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"

namespace armbench::client {
namespace {


v1::StabilityResponse Answer() {
  v1::StabilityResponse r;
  r.set_metric("max_abs_e_tail");
  r.set_tolerance(1e-3);
  r.set_metric_unit("rad");
  v1::StabilityResult* result = r.add_results();
  result->set_label("proposed");
  v1::StabilityStudy* dt = result->mutable_dt();
  dt->set_variable("dt");
  dt->set_reference_metric(5e-4);
  dt->set_largest_passing(7.07e-5);
  dt->set_smallest_failing(8.4e-5);
  dt->set_note("largest passing dt = 7.07e-05 s");
  for (auto [value, diverged] : {std::pair{1e-5, false}, {7.07e-5, false}, {8.4e-5, true}}) {
    v1::StabilityPoint* p = dt->add_points();
    p->set_value(value);
    p->set_reason(diverged ? v1::END_REASON_DIVERGED : v1::END_REASON_COMPLETED);
    if (!diverged) p->set_metric(5e-4);
    p->set_passes(!diverged);
    if (diverged) p->set_cause("step");
  }
  return r;
}

TEST(StabilityClient, TheRequestCarriesTheScenarioTheRunsAndOnlyTheGivenSettings) {
  v1::CompareRequest compare;
  compare.set_preset("paper-arm3");
  compare.mutable_options()->set_duration(1.0);
  compare.add_runs()->set_label("proposed");
  StabilitySettings settings;
  settings.dt_high = 2e-4;
  settings.skip_control_period = true;
  const v1::StabilityRequest r = ToStabilityRequest(compare, settings);
  EXPECT_EQ(r.preset(), "paper-arm3");
  EXPECT_EQ(r.options().duration(), 1.0);
  ASSERT_EQ(r.runs_size(), 1);
  EXPECT_EQ(r.runs(0).label(), "proposed");
  EXPECT_FALSE(r.dt().has_low());  // the server's default
  EXPECT_EQ(r.dt().high(), 2e-4);
  EXPECT_TRUE(r.skip_control_period());
  EXPECT_FALSE(r.has_tolerance());
  EXPECT_FALSE(r.has_relative_tolerance()) << "the server's default, 10%";
  EXPECT_TRUE(r.metric().empty());
}

// --tolerance is read as a suite's tolerance is: a percentage of the reference run's metric, or
// an amount in the metric's unit.
TEST(StabilityClient, TheToleranceIsRelativeAsAPercentageAndAbsoluteAsANumber) {
  v1::CompareRequest compare;
  compare.add_runs()->set_label("proposed");
  StabilitySettings settings;
  settings.tolerance = "5%";
  ASSERT_TRUE(settings.Validate().ok());
  v1::StabilityRequest r = ToStabilityRequest(compare, settings);
  EXPECT_DOUBLE_EQ(r.relative_tolerance(), 0.05);
  EXPECT_FALSE(r.has_tolerance());
  settings.tolerance = " 0.002 ";
  ASSERT_TRUE(settings.Validate().ok());
  r = ToStabilityRequest(compare, settings);
  EXPECT_DOUBLE_EQ(r.tolerance(), 0.002);
  EXPECT_FALSE(r.has_relative_tolerance());
}

TEST(StabilityClient, TheTableGivesTheBoundsAndEveryRun) {
  const std::string table = FormatStabilityTable(Answer());
  EXPECT_NE(table.find("proposed    dt     7.07e-05             8.4e-05"), std::string::npos)
      << table;
  EXPECT_NE(table.find("8.4e-05   diverged   -               no      step"), std::string::npos)
      << table;
  EXPECT_NE(table.find("|max_abs_e_tail - reference| <= 0.001 rad)"), std::string::npos) << table;
  v1::StabilityResponse relative = Answer();
  relative.set_relative_tolerance(true);
  relative.set_tolerance(0.1);
  const std::string by_ten_percent = FormatStabilityTable(relative);
  EXPECT_NE(by_ten_percent.find("|max_abs_e_tail - reference| <= 10% of |reference|"),
            std::string::npos)
      << by_ten_percent;
}

}  // namespace
}  // namespace armbench::client
