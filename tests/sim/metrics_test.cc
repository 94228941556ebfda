#include "sim/metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

namespace armbench::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using controllers::StateInfo;
using controllers::StateKind;
using controllers::Width;
constexpr StateInfo kTwoStates[] = {
    {"zeta", Width::kScalar, {}, StateKind::kAdaptive, "a state"},
    {"theta_hat", Width::kScalar, {}, StateKind::kAdaptive, "another"},
};

TEST(MetricsAccumulator, ConstantErrorGivesClosedFormIntegrals) {
  const double dt = 0.01, T = 1.0;
  MetricsAccumulator acc(2, dt, T, kInf, 0.01);
  const Eigen::Vector2d e(0.3, -0.4);  // ‖e‖ = 0.5, Σ|e_i| = 0.7
  const Eigen::Vector2d u(2.0, -1.0);
  for (int k = 0; k < 100; ++k) acc.Add(k * dt, e, u, u, true);
  const Metrics m = acc.Finish(T);
  EXPECT_DOUBLE_EQ(*m.rms_e, 0.5);
  EXPECT_DOUBLE_EQ(*m.rms_e_pre_fault, 0.5);
  EXPECT_FALSE(m.rms_e_post_fault.has_value());
  EXPECT_FALSE(m.post_fault_peak_e.has_value());
  EXPECT_FALSE(m.recovery_time.has_value());
  EXPECT_NEAR(*m.iae, 0.7 * T, 1e-12);
  EXPECT_NEAR(*m.ise, 0.25 * T, 1e-12);
  EXPECT_DOUBLE_EQ(*m.max_abs_u, 2.0);
  EXPECT_NEAR(*m.u_energy, 5.0 * T, 1e-12);
  EXPECT_DOUBLE_EQ(*m.u_tv_rate, 0.0);  // u never changes
  EXPECT_DOUBLE_EQ(*m.max_abs_e_tail, 0.4);
  EXPECT_FALSE(m.settling_time.has_value());  // ‖e‖ = 0.5 never enters the 0.01 band
  EXPECT_TRUE(m.states.empty());  // no controller states declared
}

TEST(MetricsAccumulator, SplitsAtTheFaultAndTimesTheRecovery) {
  const double dt = 0.001, T = 4.0, fault = 2.0, band = 0.01;
  MetricsAccumulator acc(1, dt, T, fault, band, kTwoStates);
  Eigen::VectorXd e(1), u(1);
  u << 0.0;
  // ‖e‖ = 0.1 until 0.5 s, 0 until the fault, 0.2 for 0.3 s after it, then 0.
  const long steps = std::lround(T / dt);
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    e[0] = t < 0.5 ? 0.1 : (t >= fault && t < fault + 0.3 ? 0.2 : 0.0);
    const double states[] = {1.0 + t, 2.0 * t};
    acc.Add(t, e, u, u, true, states);
  }
  const Metrics m = acc.Finish(T);
  // t = k·dt rounds, so a band edge (0.5 s, 2.3 s) may move by one sample: 1 of 500 (300)
  // samples of error shifts the RMS by half that fraction: 5e-5 (1.3e-4) here.
  EXPECT_NEAR(*m.rms_e_pre_fault, std::sqrt(0.01 * 0.5 / 2.0), 6e-5);
  EXPECT_NEAR(*m.rms_e_post_fault, std::sqrt(0.04 * 0.3 / 2.0), 1.5e-4);
  EXPECT_DOUBLE_EQ(*m.post_fault_peak_e, 0.2);
  EXPECT_NEAR(*m.settling_time, fault + 0.3, 1.5 * dt);
  EXPECT_NEAR(*m.recovery_time, 0.3, 1.5 * dt);
  EXPECT_NEAR(*m.Find("max_zeta"), 1.0 + T - dt, 1e-9);
  EXPECT_NEAR(*m.Find("final_theta_hat"), 2.0 * (T - dt), 1e-9);
}

TEST(MetricsAccumulator, TotalVariationCountsOnlyControlUpdates) {
  const double dt = 0.1;
  MetricsAccumulator acc(1, dt, 1.0, kInf, 0.01);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(1), u(1);
  // u alternates 0, 1, 0, 1 at control updates every other step: 9 jumps of 1 over 1 s... only
  // the 5 updates count: |1-0| + |0-1| + |1-0| + |0-1| = 4.
  for (int k = 0; k < 10; ++k) {
    u[0] = (k / 2) % 2;
    acc.Add(k * dt, e, u, u, k % 2 == 0);
  }
  EXPECT_DOUBLE_EQ(*acc.Finish(1.0).u_tv_rate, 4.0);
  EXPECT_DOUBLE_EQ(*acc.Finish(1.0).settling_time, 0.0);  // always inside the band
}

TEST(MetricsAccumulator, AppliedInputMetricsAreOnUaAtEveryStepAndCountTheSaturation) {
  // u = 100 constant; the actuator applies u_a = ±30 (a limit of 30 on joint 1), alternating at
  // every step, and 10 on joint 2 (limit 50): max |u_a| 30, ‖u_a‖² = 1000, ‖Δu_a‖₁ = 60 a step,
  // at a limit at every step.
  const double dt = 0.01, T = 1.0;
  Eigen::VectorXd limits(2);
  limits << 30.0, 50.0;
  MetricsAccumulator acc(2, dt, T, kInf, 0.01, {}, limits);
  const Eigen::Vector2d e = Eigen::Vector2d::Zero(), u(100.0, 100.0);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector2d u_a(k % 2 == 0 ? 30.0 : -30.0, k < 50 ? 10.0 : 50.0);
    acc.Add(k * dt, e, u, u_a, k == 0);
  }
  const Metrics m = acc.Finish(T);
  EXPECT_DOUBLE_EQ(*m.max_abs_u, 100.0);  // the commanded u
  EXPECT_DOUBLE_EQ(*m.max_abs_ua, 50.0);
  EXPECT_NEAR(*m.ua_energy, (50 * (900 + 100) + 50 * (900 + 2500)) * dt, 1e-9);
  EXPECT_NEAR(*m.ua_tv_rate, (99 * 60.0 + 40.0) / T, 1e-9);  // joint 2 jumps 10 → 50 once
  EXPECT_DOUBLE_EQ(*m.saturated_fraction, 1.0);  // joint 1 is always at ±30
  EXPECT_DOUBLE_EQ(*m.u_tv_rate, 0.0);
  // Without limits: no fraction.
  MetricsAccumulator free(2, dt, T, kInf, 0.01);
  free.Add(0, e, u, u, true);
  EXPECT_FALSE(free.Finish(dt).saturated_fraction.has_value());
}

TEST(MetricsAccumulator, StateMetricsComeFromTheDeclarationAndSkipNonFiniteValues) {
  // A derived scalar (no metrics), then a per-joint adaptive state (one pair per component).
  constexpr StateInfo kStates[] = {
      {"gain", Width::kScalar, {}, StateKind::kDerived, "derived"},
      {"w", Width::kPerJoint, {.input = 1}, StateKind::kAdaptive, "per joint"},
  };
  MetricsAccumulator acc(2, 0.1, 1.0, kInf, 0.01, kStates);
  const Eigen::Vector2d e = Eigen::Vector2d::Zero(), u = Eigen::Vector2d::Zero();
  const double updates[][3] = {{5, 1, -1}, {6, 3, kNaN}, {7, 2, -4}};
  for (const auto& states : updates) acc.Add(0, e, u, u, true, states);
  const double between[] = {kNaN, 100, 100};  // not an update: ignored
  acc.Add(0, e, u, u, false, between);
  const Metrics m = acc.Finish(1.0);
  ASSERT_EQ(m.states.size(), 4u);
  EXPECT_EQ(m.states[0].first, "max_w1");
  EXPECT_EQ(m.states[1].first, "max_w2");
  EXPECT_EQ(m.states[2].first, "final_w1");
  EXPECT_EQ(m.states[3].first, "final_w2");
  EXPECT_EQ(*m.Find("max_w1"), 3.0);
  EXPECT_EQ(*m.Find("max_w2"), -1.0);
  EXPECT_EQ(*m.Find("final_w1"), 2.0);
  EXPECT_EQ(*m.Find("final_w2"), -4.0);
  EXPECT_FALSE(m.Find("max_gain").has_value());
}

TEST(RunMetrics, ListsTheTableThenTheStateMetricsInNamedOrderWithThePlantsUnits) {
  const scenes::PlantUnits arm{"rad", "N·m"}, mimo{"", ""};
  const std::vector<MetricInfo> infos = RunMetrics(3, arm, kTwoStates, /*controllability=*/true);
  MetricsAccumulator acc(3, 0.1, 1.0, kInf, 0.01, kTwoStates);
  const double states[] = {1, 2};
  acc.Add(0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), true,
          states);
  const Metrics metrics = acc.Finish(0.1);
  const auto named = metrics.Named();  // views into `metrics`: it must outlive them
  ASSERT_EQ(infos.size(), named.size());
  for (std::size_t i = 0; i < infos.size(); ++i) EXPECT_EQ(infos[i].name, named[i].first);
  ASSERT_EQ(infos.size(), std::size(kMetricTable) + 4);
  EXPECT_EQ(infos.back().name, "final_theta_hat");
  EXPECT_FALSE(infos.back().lower_is_better);
  EXPECT_NE(infos.back().definition.find("another"), std::string::npos);  // the state's doc
  const auto unit = [](const std::vector<MetricInfo>& list, std::string_view name) {
    for (const MetricInfo& info : list) {
      if (info.name == name) return info.unit;
    }
    return std::string("?");
  };
  EXPECT_EQ(unit(infos, "iae"), "rad·s");
  EXPECT_EQ(unit(infos, "ise"), "rad²·s");
  EXPECT_EQ(unit(infos, "u_energy"), "N²·m²·s");
  EXPECT_EQ(unit(infos, "u_tv_rate"), "N·m/s");
  EXPECT_EQ(unit(infos, "controllability_first_violation_time"), "s");
  // Without the controllability measurement its rows are not listed: the run cannot have them.
  const std::vector<MetricInfo> dimensionless = RunMetrics(2, mimo, {});
  EXPECT_EQ(unit(dimensionless, "controllability_min_margin"), "?");
  EXPECT_EQ(unit(dimensionless, "alpha_min_eigenvalue"), "?");
  EXPECT_EQ(unit(dimensionless, "rms_e"), "");
  EXPECT_EQ(unit(dimensionless, "iae"), "s");
  EXPECT_EQ(unit(dimensionless, "u_tv_rate"), "1/s");
  for (const MetricInfo& info : dimensionless) {
    EXPECT_TRUE(info.lower_is_better) << info.name;
    EXPECT_FALSE(info.definition.empty()) << info.name;
  }
}

// The names a suite may check before any run: the table's, and max_/final_ of the adaptive
// states the registry's laws declare (proposed: ζ, θ̂; song_huang: θ̂), never of derived ones.
TEST(KnownMetricNames, AreTheTableAndTheRegisteredLawsAdaptiveStates) {
  const std::vector<std::string> names = KnownMetricNames();
  ASSERT_GE(names.size(), std::size(kMetricTable));
  for (std::size_t i = 0; i < std::size(kMetricTable); ++i) {
    EXPECT_EQ(names[i], kMetricTable[i].name);
  }
  for (const char* name : {"rms_e", "saturated_fraction", "controllability_min_margin",
                           "max_zeta", "final_zeta", "max_theta_hat", "final_theta_hat"}) {
    EXPECT_TRUE(IsKnownMetricName(name)) << name;
  }
  for (const char* name : {"rms_ee", "max_hbar", "max_s", "max_s1", "final_", "max_zeta1", ""}) {
    EXPECT_FALSE(IsKnownMetricName(name)) << name;
  }
  EXPECT_EQ(std::count(names.begin(), names.end(), "max_theta_hat"), 1);
}

}  // namespace
}  // namespace armbench::sim
