// The stages the loop tests do not check against their own computation (tests/sim/
// fault_stages_test.cc has the delay, lock, rate limit, bias, noise, float and hard-over): each
// against its formula, and the chains' order and Reset().

#include "scenes/fault_chains.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace armbench::scenes {
namespace {

constexpr double kDt = 1e-3;
const StageWindow kFrom1{0, 1.0, kForever};

TEST(FaultChains, LagFollowsTheFirstOrderStepResponseExactly) {
  const double T = 0.05;
  LagStage lag(kFrom1, T, kDt);
  EXPECT_EQ(lag.Step(0.5, 2.0), 2.0);  // before the window: the value itself
  // A unit step from 2 to 5 at onset: y_k = 5 − 3·e^(−k·dt/T) after k steps (exact for a
  // held input).
  for (int k = 0; k < 200; ++k) {
    const double y = lag.Step(1.0 + k * kDt, 5.0);
    EXPECT_NEAR(y, 5.0 - 3.0 * std::exp(-(k + 1) * kDt / T), 1e-12) << k;
  }
  lag.Reset();
  EXPECT_NEAR(lag.Step(1.0, 1.0), 1.0 - std::exp(-kDt / T), 1e-15);  // from rest after Reset
}

TEST(FaultChains, DeadZoneDropsSmallValuesAndShiftsLargeOnes) {
  DeadZoneStage zone(kFrom1, 0.5);
  EXPECT_EQ(zone.Step(0.0, 0.3), 0.3);
  EXPECT_EQ(zone.Step(1.0, 0.3), 0.0);
  EXPECT_EQ(zone.Step(1.0, -0.5), 0.0);
  EXPECT_EQ(zone.Step(1.0, 2.0), 1.5);
  EXPECT_EQ(zone.Step(1.0, -2.0), -1.5);
}

TEST(FaultChains, QuantizationRoundsToTheEncodersCountAndItsRate) {
  FaultScenarioSpec spec;
  spec.sensor_faults = {{"quantization", 1, SensedSignal::kQ, 0, kForever, {1000}},
                        {"quantization", 1, SensedSignal::kDq, 0, kForever, {1000}}};
  const FaultCheckContext context{2, 1e-4, 1.0, &spec};
  const double period = 2e-3;
  auto chain = SensorChain::Create(spec, context, period, base::FieldPath());
  ASSERT_TRUE(chain.ok()) << chain.status();
  Eigen::VectorXd q(2), dq(2);
  q << 0.1234, 0.1234;
  dq << 1.2345, 1.2345;
  chain->Measure(0.0, q, dq);
  const double count = 2 * std::numbers::pi / 1000;
  EXPECT_DOUBLE_EQ(chain->q()[0], count * std::round(0.1234 / count));  // 20 counts
  EXPECT_NEAR(chain->q()[0], 20 * count, 1e-15);
  EXPECT_DOUBLE_EQ(chain->dq()[0], count / period * std::round(1.2345 / (count / period)));
  EXPECT_EQ(chain->q()[1], 0.1234);  // joint 2 exact
}

TEST(FaultChains, DriftGrowsLinearlyFromOnsetAndFrozenHoldsTheLastValueBefore) {
  DriftStage drift(kFrom1, 0.5);
  EXPECT_EQ(drift.Step(0.9, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(drift.Step(3.0, 1.0), 2.0);  // 1 + 0.5·(3 − 1)
  FrozenStage frozen(kFrom1);
  EXPECT_EQ(frozen.Step(0.8, 7.0), 7.0);
  EXPECT_EQ(frozen.Step(0.9, 8.0), 8.0);
  EXPECT_EQ(frozen.Step(1.0, 9.0), 8.0);
  EXPECT_EQ(frozen.Step(2.0, 10.0), 8.0);
  frozen.Reset();
  EXPECT_EQ(frozen.Step(1.5, 4.0), 4.0);  // no value before: the first is held
  EXPECT_EQ(frozen.Step(1.6, 5.0), 4.0);
}

TEST(FaultChains, DropoutHoldsTheLastValueAtItsRateAndRepeatsAfterReset) {
  DropoutStage never({0, 0.0, kForever}, 0.0, 1), always({0, 0.0, kForever}, 1.0, 1);
  EXPECT_EQ(never.Step(0.0, 1.0), 1.0);
  EXPECT_EQ(never.Step(0.1, 2.0), 2.0);
  EXPECT_EQ(always.Step(0.0, 1.0), 1.0);  // nothing held yet
  EXPECT_EQ(always.Step(0.1, 2.0), 1.0);
  const double p = 0.3;
  const int n = 20000;
  DropoutStage some({0, 0.0, kForever}, p, 42);
  int dropped = 0;
  double first[50];
  for (int k = 0; k < n; ++k) {
    const double y = some.Step(k * kDt, k + 1.0);  // a new value every tick
    if (y != k + 1.0) ++dropped;
    if (k < 50) first[k] = y;
  }
  // Binomial: within 3σ of n·p (the first tick cannot drop: it has nothing to hold).
  EXPECT_LT(std::abs(dropped - n * p), 3 * std::sqrt(n * p * (1 - p)));
  some.Reset();
  for (int k = 0; k < 50; ++k) EXPECT_EQ(some.Step(k * kDt, k + 1.0), first[k]) << k;
}

TEST(FaultChains, TheActuatorChainAppliesItsStagesInTheDocumentedOrder) {
  FaultScenarioSpec spec;
  spec.saturation_limits = {10.0};
  // Listed out of order: the chain still runs dead zone → rate limit → lock.
  spec.actuator_faults = {{"lock", 1, SensedSignal::kQ, 2.0, kForever, {std::nan("")}},
                          {"rate_limit", 1, SensedSignal::kQ, 0.0, kForever, {1000.0}},
                          {"dead_zone", 1, SensedSignal::kQ, 0.0, kForever, {1.0}}};
  const FaultCheckContext context{1, kDt, 10.0, &spec};
  auto chain = ActuatorChain::Create(spec, context, base::FieldPath());
  ASSERT_TRUE(chain.ok()) << chain.status();
  Eigen::VectorXd u_a(1);
  u_a << 5.0;
  chain->Shape(0.0, u_a);
  EXPECT_EQ(u_a[0], 1.0);  // dead zone 5 → 4, then rate limited from 0 by 1000·dt = 1
  u_a << 5.0;
  chain->Shape(kDt, u_a);
  EXPECT_EQ(u_a[0], 2.0);
  u_a << 5.0;
  chain->Shape(2.0, u_a);
  EXPECT_EQ(u_a[0], 3.0);  // the lock holds the onset output
  u_a << -5.0;
  chain->Shape(3.0, u_a);
  EXPECT_EQ(u_a[0], 3.0);
  chain->Reset();
  u_a << 5.0;
  chain->Shape(0.0, u_a);
  EXPECT_EQ(u_a[0], 1.0);  // the same as the first run
}

}  // namespace
}  // namespace armbench::scenes
