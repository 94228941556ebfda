// The actuator and sensor stages in the closed loop, each checked against a computation of its
// own (issue 22 point 7): the delay against b·ρ·u(t − τ) + ε, the lock against its onset value,
// the rate limit against r·dt, the sensor bias against the true error it leaves under computed
// torque, the noise against its moments and against SplitMix64's draws.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "base/split_mix64.h"
#include "scenarios/fault_presets.h"
#include "scenarios/scenario_params.h"
#include "scenarios/presets.h"
#include "sim/simulation.h"

namespace armbench::sim {
namespace {

using scenes::SensedSignal;
using scenes::StageFault;

// paper-arm3 for `duration` at dt = 1e-4 with the computed-torque law (the proposed law needs
// dt ≤ 5e-5: docs/choices.md), every step recorded, the law updated every step.
scenarios::Scenario Arm3(double duration) {
  auto s = scenarios::FindPreset("paper-arm3");
  EXPECT_TRUE(s.ok()) << s.status();
  s->options.dt = 1e-4;
  s->options.duration = duration;
  s->options.decimation = 1;
  s->options.control_period = 0;
  s->options.controllability.alpha = scenarios::AlphaKind::kOff;
  auto law = scenarios::TunedController("computed_torque", "paper-arm3");
  EXPECT_TRUE(law.ok()) << law.status();
  s->controller = *law;
  return *s;
}

Trajectory RunOf(const scenarios::Scenario& scenario, RunResult* result = nullptr) {
  auto sim = Simulation::Create(scenario);
  EXPECT_TRUE(sim.ok()) << sim.status();
  Trajectory trajectory(**sim);
  const RunResult r = (*sim)->Run(&trajectory);
  EXPECT_EQ(r.reason, EndReason::kCompleted) << r.detail;
  if (result != nullptr) *result = r;
  return trajectory;
}

const std::vector<double>& Col(const Trajectory& t, const char* name) {
  const std::vector<double>* column = t.column(name);
  EXPECT_NE(column, nullptr) << name;
  static const std::vector<double> kNone;
  return column != nullptr ? *column : kNone;
}

constexpr int kM = 3;

TEST(FaultStages, DelayGivesThePaperStageOfTheCommandTauEarlierBitForBit) {
  scenarios::Scenario s = Arm3(0.2);
  // ρ read back from its column, ε a constant: u_a,2 = b·ρ2·u2(t − τ) + ε2 can be recomputed.
  s.faults.actuators[1].segments = {{0.0, scenes::kForever, "0.9+0.1*sin(t)", "0.5"}};
  s.faults.saturation_limits = {30.0};
  const int delay_steps = 7;
  s.faults.actuator_faults = {
      {"delay", 2, SensedSignal::kQ, 0.0, scenes::kForever, {delay_steps * s.options.dt}}};
  const Trajectory t = RunOf(s);
  const std::vector<double>& u = Col(t, "u");
  const std::vector<double>& u_a = Col(t, "u_a");
  const std::vector<double>& rho = Col(t, "rho");
  ASSERT_GT(t.size(), 100);
  for (std::int64_t k = 0; k < t.size(); ++k) {
    const auto at = static_cast<std::size_t>(k * kM + 1);
    const double delayed =
        k >= delay_steps ? u[static_cast<std::size_t>((k - delay_steps) * kM + 1)] : 0.0;
    const double expected = std::clamp(1.0 * rho[at] * delayed + 0.5, -30.0, 30.0);
    ASSERT_EQ(u_a[at], expected) << "step " << k;
  }
  // The other actuators are not delayed: actuator 1 follows u at once (its ε is the preset's).
  EXPECT_NE(u_a[0], 0.0);
}

TEST(FaultStages, LockHoldsTheActuatorsOutputAtOnsetOrTheGivenValue) {
  scenarios::Scenario s = Arm3(0.3);
  const Trajectory healthy = RunOf(s);
  const double onset = 0.1;
  s.faults.actuator_faults = {{"lock", 1, SensedSignal::kQ, onset, scenes::kForever, {NAN}},
                              {"lock", 3, SensedSignal::kQ, onset, 0.2, {1.25}}};
  const Trajectory locked = RunOf(s);
  const auto k0 = static_cast<std::size_t>(std::llround(onset / s.options.dt));
  // Up to the onset step the runs are the same; actuator 1 then keeps the value it gave there.
  const double held = Col(healthy, "u_a")[k0 * kM];
  const std::vector<double>& u_a = Col(locked, "u_a");
  EXPECT_EQ(u_a[(k0 - 1) * kM], Col(healthy, "u_a")[(k0 - 1) * kM]);
  for (std::size_t k = k0; k < static_cast<std::size_t>(locked.size()); ++k) {
    ASSERT_EQ(u_a[k * kM], held) << "step " << k;
  }
  // Actuator 3 at its given value inside [0.1, 0.2) only.
  const auto k1 = static_cast<std::size_t>(std::llround(0.2 / s.options.dt));
  for (std::size_t k = k0; k < k1; ++k) ASSERT_EQ(u_a[k * kM + 2], 1.25) << "step " << k;
  EXPECT_NE(u_a[k1 * kM + 2], 1.25);
}

TEST(FaultStages, RateLimitKeepsEachStepsChangeWithinRateTimesDt) {
  scenarios::Scenario s = Arm3(0.2);
  const double rate = 50.0;  // N·m/s: far below what the law asks at the start
  for (int joint = 1; joint <= kM; ++joint) {
    s.faults.actuator_faults.push_back(
        {"rate_limit", joint, SensedSignal::kQ, 0.0, scenes::kForever, {rate}});
  }
  const Trajectory t = RunOf(s);
  const std::vector<double>& u_a = Col(t, "u_a");
  const std::vector<double>& u = Col(t, "u");
  const double step = rate * s.options.dt;
  bool limited = false;
  for (std::size_t k = 1; k < static_cast<std::size_t>(t.size()); ++k) {
    for (std::size_t i = 0; i < kM; ++i) {
      const double change = std::abs(u_a[k * kM + i] - u_a[(k - 1) * kM + i]);
      // The clamp's bound y ± r·dt is rounded once: half an ulp of it.
      const double rounding = std::nextafter(std::abs(u_a[(k - 1) * kM + i]) + step, INFINITY) -
                              (std::abs(u_a[(k - 1) * kM + i]) + step);
      ASSERT_LE(change, step + rounding) << "step " << k << " actuator " << i + 1;
    }
    limited = limited || std::abs(u[k * kM] - u_a[k * kM]) > 1.0;
  }
  EXPECT_TRUE(limited) << "the limit never acted: the test says nothing";
}

TEST(FaultStages, SensorBiasOnQ1LeavesComputedTorqueWithTrueErrorMinusBias) {
  scenarios::Scenario s = Arm3(3.0);
  // A set point without gravity, faults or disturbance: computed torque's equilibrium is where
  // the error it reads vanishes, whatever its model's state (C = G = 0 at rest), so a bias β on
  // q1 leaves the true error at exactly −β (kp = 400, kd = 40 settle in well under 3 s).
  s.faults.actuators.clear();
  s.faults.disturbances.clear();
  s.scene.arm.gravity.setZero();
  for (int i = 0; i < kM; ++i) {
    s.reference.sinusoids[static_cast<std::size_t>(i)].amplitude = 0.0;
    s.scene.q0[i] = s.reference.sinusoids[static_cast<std::size_t>(i)].offset;
  }
  const Trajectory healthy = RunOf(s);
  const double bias = 0.05;
  s.faults.sensor_faults = {{"bias", 1, SensedSignal::kQ, 0.0, scenes::kForever, {bias}}};
  const Trajectory biased = RunOf(s);
  const std::size_t last = static_cast<std::size_t>(biased.size() - 1);
  EXPECT_EQ(Col(healthy, "e")[last * kM], 0.0);  // at the set point from the start
  EXPECT_NEAR(Col(biased, "e")[last * kM], -bias, 1e-9);
  EXPECT_NEAR(Col(biased, "e")[last * kM + 1], 0.0, 1e-9);
  EXPECT_NEAR(Col(biased, "e")[last * kM + 2], 0.0, 1e-9);
  // What the law read: q_meas = q + β on joint 1, the true q elsewhere.
  EXPECT_EQ(Col(biased, "q_meas")[last * kM], Col(biased, "q")[last * kM] + bias);
  EXPECT_EQ(Col(biased, "q_meas")[last * kM + 2], Col(biased, "q")[last * kM + 2]);
  EXPECT_EQ(healthy.column("q_meas"), nullptr);  // recorded only with a sensor fault
}

TEST(FaultStages, SensorNoiseHasItsMomentsAndTheSeedsDraws) {
  scenarios::Scenario s = Arm3(0.5);
  const double sigma = 1e-3;
  const std::uint64_t seed = 2026;
  s.faults.sensor_faults = {{"noise", 2, SensedSignal::kDq, 0.0, scenes::kForever,
                             {sigma, static_cast<double>(seed)}}};
  const Trajectory a = RunOf(s);
  const Trajectory again = RunOf(s);
  const std::vector<double>& measured = Col(a, "dq_meas");
  const std::vector<double>& dq = Col(a, "dq");
  const auto n = static_cast<std::size_t>(a.size());
  // The draws are SplitMix64's Box–Muller normals, one per control tick.
  base::SplitMix64 reference(seed);
  double sum = 0, squares = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double noise = measured[k * kM + 1] - dq[k * kM + 1];
    const double draw = reference.Normal(0.0, sigma);
    ASSERT_NEAR(noise, draw, 1e-15 + 4e-16 * std::abs(dq[k * kM + 1])) << "tick " << k;
    sum += noise;
    squares += noise * noise;
    ASSERT_EQ(measured[k * kM], dq[k * kM]);  // joint 1 is not noisy
  }
  const double mean = sum / static_cast<double>(n);
  const double std = std::sqrt(squares / static_cast<double>(n) - mean * mean);
  EXPECT_LT(std::abs(mean), 3.0 * sigma / std::sqrt(static_cast<double>(n)));
  EXPECT_LT(std::abs(std - sigma), 3.0 * sigma / std::sqrt(2.0 * static_cast<double>(n)));
  EXPECT_EQ(Col(again, "dq_meas"), measured);  // same seed, same draws
  s.faults.sensor_faults[0].params[1] = static_cast<double>(seed + 1);
  EXPECT_NE(Col(RunOf(s), "dq_meas"), measured);
}

TEST(FaultStages, FloatAndHardOverOverrideTheActuatorInTheirWindow) {
  scenarios::Scenario s = Arm3(0.1);
  s.faults.saturation_limits = {20.0, 15.0, 10.0};
  s.faults.actuator_faults = {{"float", 1, SensedSignal::kQ, 0.05, scenes::kForever, {}},
                              {"hard_over", 2, SensedSignal::kQ, 0.05, scenes::kForever, {-1.0}}};
  RunResult result;
  const Trajectory t = RunOf(s, &result);
  const std::vector<double>& u_a = Col(t, "u_a");
  for (std::size_t k = 500; k < static_cast<std::size_t>(t.size()); ++k) {
    ASSERT_EQ(u_a[k * kM], 0.0);
    ASSERT_EQ(u_a[k * kM + 1], -15.0);
  }
  EXPECT_NE(u_a[499 * kM], 0.0);
  EXPECT_DOUBLE_EQ(result.fault_time, 0.05);
  auto sim = Simulation::Create(s);
  ASSERT_TRUE(sim.ok());
  // Stuck actuators leave the paper's assumptions: the run says so and goes ahead.
  const auto& warnings = (*sim)->warnings();
  EXPECT_TRUE(std::any_of(warnings.begin(), warnings.end(), [](const std::string& w) {
    return w.find("faults.actuator_faults[1].hard_over") != std::string::npos;
  }));
}

TEST(FaultStages, BadValuesAreRefusedNamingTheFieldAndTheBound) {
  struct Case {
    StageFault fault;
    bool sensor;
    std::string message;
  };
  const double forever = scenes::kForever;
  const Case cases[] = {
      {{"delay", 1, SensedSignal::kQ, 0, forever, {-0.01}}, false,
       "faults.actuator_faults[0].delay.tau: must be > 0, got -0.01"},
      {{"delay", 1, SensedSignal::kQ, 0, forever, {5.0}}, false,
       "faults.actuator_faults[0].delay.tau: must be <= the run's duration 1, got 5"},
      {{"delay", 1, SensedSignal::kQ, 0, forever, {0.00015}}, false,
       "faults.actuator_faults[0].delay.tau: must be a multiple of dt = 1e-04, got 0.00015"},
      {{"rate_limit", 1, SensedSignal::kQ, 0, forever, {0.0}}, false,
       "faults.actuator_faults[0].rate_limit.rate: must be > 0, got 0"},
      {{"lock", 2, SensedSignal::kQ, 0, forever, {45.0}}, false,
       "faults.actuator_faults[0].lock.value: must be within the saturation limit ±30, got 45"},
      {{"stuck", 1, SensedSignal::kQ, 0, forever, {}}, false,
       "faults.actuator_faults[0]: unknown fault kind 'stuck' (known: delay, dead_zone"},
      {{"lock", 4, SensedSignal::kQ, 0, forever, {NAN}}, false,
       "faults.actuator_faults[0].joint: must be in [1, 3], got 4"},
      {{"noise", 1, SensedSignal::kQ, 0, forever, {-1e-3, 1}}, true,
       "faults.sensor_faults[0].noise.std: must be >= 0, got -0.001"},
      {{"dropout", 1, SensedSignal::kQ, 0, forever, {1.5, 1}}, true,
       "faults.sensor_faults[0].dropout.probability: must be in [0, 1], got 1.5"},
      {{"bias", 1, SensedSignal::kQ, 2, 1, {0.1}}, true,
       "faults.sensor_faults[0].t_end: must be > t_start = 2, got 1"},
  };
  for (const Case& c : cases) {
    scenarios::Scenario s = Arm3(1.0);
    s.faults.saturation_limits = {30.0};
    (c.sensor ? s.faults.sensor_faults : s.faults.actuator_faults) = {c.fault};
    auto sim = Simulation::Create(s);
    ASSERT_FALSE(sim.ok()) << c.message;
    EXPECT_EQ(sim.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(std::string(sim.status().message()).find(c.message), std::string::npos)
        << sim.status().message();
  }
}

// Each class's preset builds at both severities, its faults differ between them, and a short
// run of it completes; the RunHeader warns of what leaves the paper.
TEST(FaultStages, EveryFaultClassPresetBuildsAtBothSeveritiesAndWarns) {
  for (const scenarios::FaultClassPreset& c : scenarios::FaultClassPresets()) {
    SCOPED_TRACE(std::string(c.name));
    auto preset = scenarios::FindPreset(c.name);
    ASSERT_TRUE(preset.ok()) << preset.status();
    auto paper = scenarios::FindPreset("paper-arm3");
    ASSERT_TRUE(paper.ok());
    scenarios::Scenario severe = *paper;
    scenarios::DeclareParam(severe, "severity", 2.0);
    c.apply(severe);
    EXPECT_NE(severe.faults.actuator_faults.size() + severe.faults.sensor_faults.size(), 0u);
    // The bound values follow the severity: the severe preset's faults are not the mild one's.
    const auto values = [](const scenarios::Scenario& x) {
      std::vector<double> v;
      for (const auto* list : {&x.faults.actuator_faults, &x.faults.sensor_faults}) {
        for (const scenes::StageFault& f : *list) {
          v.push_back(f.t_end);
          for (double p : f.params) {
            if (!std::isnan(p)) v.push_back(p);
          }
        }
      }
      return v;
    };
    EXPECT_NE(values(severe), values(*preset));
    for (scenarios::Scenario s : {*preset, severe}) {
      s.options.duration = 0.01;
      s.options.controllability.alpha = scenarios::AlphaKind::kOff;
      auto sim = Simulation::Create(s);
      ASSERT_TRUE(sim.ok()) << sim.status();
      EXPECT_FALSE((*sim)->warnings().empty());
      EXPECT_EQ((*sim)->Run(nullptr).reason, EndReason::kCompleted);
    }
  }
}

}  // namespace
}  // namespace armbench::sim
