#include "sim/simulation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <functional>
#include <latch>
#include <memory>
#include <span>
#include <limits>
#include <thread>
#include <tuple>
#include <vector>

#include "controllers/pd.h"
#include "controllers/proposed.h"
#include "controllers/registry.h"
#include "scenarios/presets.h"
#include "scenes/model_catalogue.h"

namespace armbench::sim {
namespace {

// A recorded column by name; the run must have it.
const std::vector<double>& Col(const Trajectory& tr, std::string_view name) {
  const std::vector<double>* column = tr.column(name);
  EXPECT_NE(column, nullptr) << name;
  static const std::vector<double> kNone;
  return column != nullptr ? *column : kNone;
}


using ::testing::HasSubstr;

scenarios::Scenario Preset(std::string_view name, double duration) {
  auto s = scenarios::FindPreset(name);
  EXPECT_TRUE(s.ok()) << s.status();
  s->options.duration = duration;
  s->options.dt = 1e-5;  // the presets' step, stated here because the counts below depend on it
  s->options.decimation = 1;
  return *s;
}

Trajectory RunToTrajectory(const scenarios::Scenario& scenario, RunResult* result = nullptr) {
  auto sim = Simulation::Create(scenario);
  EXPECT_TRUE(sim.ok()) << sim.status();
  Trajectory trajectory(**sim);
  RunResult r = (*sim)->Run(&trajectory);
  if (result != nullptr) *result = r;
  return trajectory;
}

void ExpectBitIdentical(const Trajectory& a, const Trajectory& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.signals(), b.signals());
  for (const SignalInfo& signal : a.signals()) {
    const std::vector<double>& ca = *a.column(signal.name);
    const std::vector<double>& cb = *b.column(signal.name);
    ASSERT_EQ(ca.size(), cb.size()) << signal.name;
    // memcmp semantics: NaN == NaN bitwise, -0 != +0.
    EXPECT_EQ(0, std::memcmp(ca.data(), cb.data(), ca.size() * sizeof(double))) << signal.name;
  }
}

// Step counts beyond what a double counts exactly are refused before any integer conversion:
// a control_period / dt beyond int64 would overflow the cast and run as control_period = dt.
TEST(Simulation, RefusesStepCountsBeyondTwoToThe53BeforeCastingThem) {
  scenarios::Scenario s = Preset("paper-arm3", 1.0);
  s.options.control_period = 1e14;  // 1e19 steps of dt
  EXPECT_EQ(std::string(Simulation::Create(s).status().message()),
            "options.control_period: must be such that control_period / dt <= 2^53 = "
            "9007199254740992 steps, got 1e+19");
  s = Preset("paper-arm3", 1.0);
  s.options.dt = 5e-324;
  EXPECT_EQ(std::string(Simulation::Create(s).status().message()),
            "options.dt: must be such that duration / dt <= 2^53 = 9007199254740992 steps, got "
            "inf");
}

TEST(Simulation, PrintsIntegersAsIntegersAndDoublesInFull) {
  scenarios::Scenario s = Preset("paper-arm3", 1.0);
  s.options.decimation = std::numeric_limits<int>::min();
  EXPECT_EQ(std::string(Simulation::Create(s).status().message()),
            "options.decimation: must be >= 1, got -2147483648");
  s = Preset("paper-arm3", 1.0);
  s.options.control_period = 1.0000001e-5;
  EXPECT_EQ(std::string(Simulation::Create(s).status().message()),
            "options.control_period: must be a multiple of dt = 1e-05, got 1.0000001e-05");
}

TEST(Simulation, RefusesBadOptionsNamingTheField) {
  scenarios::Scenario s = Preset("paper-arm3", 1.0);
  s.options.dt = -1;
  EXPECT_THAT(std::string(Simulation::Create(s).status().message()), HasSubstr("options.dt: must be > 0"));
  s = Preset("paper-arm3", 1.0);
  s.options.control_period = 1.5e-5;
  EXPECT_THAT(std::string(Simulation::Create(s).status().message()),
              HasSubstr("options.control_period: must be a multiple of dt"));
  s = Preset("paper-arm3", 1.0);
  s.options.decimation = 0;
  EXPECT_THAT(std::string(Simulation::Create(s).status().message()), HasSubstr("options.decimation"));
  s = Preset("paper-arm3", 1.0);
  s.controller.params.As<controllers::ProposedParams>().k = -1;
  EXPECT_THAT(std::string(Simulation::Create(s).status().message()),
              HasSubstr("controller.proposed.k: must be > 0, got -1"));
  s = Preset("paper-mimo2", 1.0);
  s.controller = *scenarios::TunedController("computed_torque", s.name);
  EXPECT_THAT(std::string(Simulation::Create(s).status().message()), HasSubstr("controller.computed_torque"));
}

TEST(Simulation, RecordsOneSamplePerDecimatedStepWithEverySignal) {
  scenarios::Scenario s = Preset("paper-arm3", 0.01);
  RunResult full_result;
  const Trajectory full = RunToTrajectory(s, &full_result);
  EXPECT_EQ(full_result.reason, EndReason::kCompleted);
  EXPECT_EQ(full_result.steps, 1000);
  EXPECT_EQ(full.size(), 1000);
  EXPECT_DOUBLE_EQ(Col(full, "t")[999], 0.00999);
  EXPECT_DOUBLE_EQ(full_result.end_time, 0.01);

  s.options.decimation = 7;
  const Trajectory sparse = RunToTrajectory(s);
  ASSERT_EQ(sparse.size(), 143);  // ceil(1000 / 7)
  for (std::int64_t k = 0; k < sparse.size(); ++k) {
    EXPECT_EQ(Col(sparse, "t")[k], Col(full, "t")[7 * k]);
    EXPECT_EQ(Col(sparse, "q")[3 * k + 2], Col(full, "q")[3 * 7 * k + 2]);
    EXPECT_EQ(Col(sparse, "zeta")[k], Col(full, "zeta")[7 * k]);
  }
}

std::vector<std::string> SignalNames(const Simulation& sim) {
  std::vector<std::string> names;
  for (const SignalInfo& signal : sim.signals()) names.push_back(signal.name);
  return names;
}

TEST(Simulation, RecordsTheLoopsSignalsThenTheControllersOwn) {
  scenarios::Scenario s = Preset("paper-arm3", 0.001);
  // The preset measures Assumption 4 with the paper's α (Alpha): λ*_m and λ*_M follow the
  // loop's own signals.
  const std::vector<std::string> loop = {"t",       "q",       "dq",    "q_ref",   "e",
                                         "u",       "u_a",     "rho",   "u_min",   "u_max",
                                         "u_a_min", "u_a_max", "controllability_lambda_min",
                                         "controllability_lambda_max"};
  const auto with = [&](std::vector<std::string> own) {
    std::vector<std::string> all = loop;
    all.insert(all.end(), own.begin(), own.end());
    return all;
  };
  const std::pair<std::string, std::vector<std::string>> cases[] = {
      {"proposed", with({"s", "zeta", "theta_hat", "hbar"})},
      {"proposed_known", with({"s", "theta_hat"})},
      {"song_huang", with({"s", "theta_hat"})},
      {"sliding_mode", with({"s"})},
      {"pd", loop},
      {"computed_torque", loop},
      {"open_loop", loop},
  };
  for (const auto& [kind, names] : cases) {
    s.controller = *scenarios::TunedController(kind, s.name);
    auto sim = Simulation::Create(s);
    ASSERT_TRUE(sim.ok()) << sim.status();
    EXPECT_EQ(SignalNames(**sim), names) << kind;
    Trajectory tr(**sim);
    (*sim)->Run(&tr);
    for (const SignalInfo& signal : (*sim)->signals()) {
      EXPECT_EQ(Col(tr, signal.name).size(), static_cast<std::size_t>(100 * signal.width))
          << signal.name;
    }
    // The metrics of the adaptive states come with their declaration.
    std::vector<std::string> metrics;
    for (const MetricInfo& info : (*sim)->metrics()) metrics.push_back(info.name);
    const bool has_zeta = kind == "proposed";
    const bool has_theta = std::count(names.begin(), names.end(), "theta_hat") == 1;
    EXPECT_EQ(std::count(metrics.begin(), metrics.end(), "max_zeta"), has_zeta ? 1 : 0);
    EXPECT_EQ(std::count(metrics.begin(), metrics.end(), "final_theta_hat"), has_theta ? 1 : 0);
    EXPECT_EQ(std::count(metrics.begin(), metrics.end(), "max_hbar"), 0);  // derived: none
  }
  EXPECT_EQ(Col(RunToTrajectory(s), "u").size(), 300u);
}

// max (or min) of component i of a per-joint column over the samples with t < t_end.
double Extreme(const Trajectory& tr, std::string_view column, int i, double t_end, bool max) {
  const std::vector<double>& t = Col(tr, "t");
  const std::vector<double>& v = Col(tr, column);
  double out = max ? -std::numeric_limits<double>::infinity()
                   : std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < t.size() && t[k] < t_end; ++k) {
    out = max ? std::max(out, v[3 * k + i]) : std::min(out, v[3 * k + i]);
  }
  return out;
}

TEST(Simulation, EnvelopesShowWhatDecimationHides) {
  // The proposed law chatters at the step rate on paper-arm3: a 100th-step sample sees one
  // side of it. Over a window both decimations tile exactly ([0, 0.101 s) = 101 windows of 100
  // steps = 100 of 101), the envelopes reach the full-rate extremes, whatever the decimation.
  scenarios::Scenario s = Preset("paper-arm3", 0.2);
  const Trajectory every = RunToTrajectory(s);
  s.options.decimation = 100;
  const Trajectory by100 = RunToTrajectory(s);
  s.options.decimation = 101;
  const Trajectory by101 = RunToTrajectory(s);
  const double window = 0.101 - 1e-9;
  for (int i = 0; i < 3; ++i) {
    for (const auto& [signal, low, high] :
         {std::tuple{"u", "u_min", "u_max"}, std::tuple{"u_a", "u_a_min", "u_a_max"}}) {
      const double full_max = Extreme(every, signal, i, window, true);
      const double full_min = Extreme(every, signal, i, window, false);
      EXPECT_EQ(Extreme(by100, high, i, window, true), full_max) << high << i;
      EXPECT_EQ(Extreme(by101, high, i, window, true), full_max) << high << i;
      EXPECT_EQ(Extreme(by100, low, i, window, false), full_min) << low << i;
      EXPECT_EQ(Extreme(by101, low, i, window, false), full_min) << low << i;
      // At decimation 1 a window is one step: the envelope is the value.
      EXPECT_EQ(Col(every, high), Col(every, signal));
    }
  }
  // Each sample's envelope brackets its own value, and the last one covers the run's tail.
  const std::vector<double>& u = Col(by101, "u");
  for (std::size_t j = 0; j < u.size(); ++j) {
    EXPECT_LE(Col(by101, "u_min")[j], u[j]);
    EXPECT_GE(Col(by101, "u_max")[j], u[j]);
  }
  EXPECT_EQ(Extreme(by101, "u_max", 0, 1.0, true), Extreme(every, "u", 0, 1.0, true));
  // What the samples alone would show: less than the envelope (why it is recorded).
  double sampled = 0, enveloped = 0;
  for (int i = 0; i < 3; ++i) {
    sampled = std::max(sampled, Extreme(by100, "u", i, 1.0, true));
    enveloped = std::max(enveloped, Extreme(by100, "u_max", i, 1.0, true));
  }
  EXPECT_LT(sampled, enveloped);
}

TEST(Simulation, ADivergedRunEmitsItsLastPartialWindow) {
  scenarios::Scenario s = Preset("paper-arm3", 1.0);
  s.options.decimation = 1000;
  s.options.max_joint_velocity = 1e-3;  // over it within the first window
  RunResult r;
  const Trajectory tr = RunToTrajectory(s, &r);
  ASSERT_EQ(r.reason, EndReason::kDiverged);
  ASSERT_LT(r.steps, 1000);
  EXPECT_EQ(r.samples, 1);
  EXPECT_EQ(tr.size(), 1);
}

TEST(Simulation, MetricsOfTheAppliedInputSeeTheSaturation) {
  scenarios::Scenario s = Preset("paper-arm3", 0.2);
  s.faults.saturation_limits = {50.0};
  RunResult r;
  RunToTrajectory(s, &r);
  ASSERT_EQ(r.reason, EndReason::kCompleted) << r.detail;
  EXPECT_GT(*r.metrics.max_abs_u, 50.0);  // the law asks for more than the actuators give
  EXPECT_DOUBLE_EQ(*r.metrics.max_abs_ua, 50.0);
  EXPECT_GT(*r.metrics.saturated_fraction, 0.0);
  EXPECT_LE(*r.metrics.saturated_fraction, 1.0);
  EXPECT_LT(*r.metrics.ua_energy, *r.metrics.u_energy);
}

TEST(Simulation, UnitsComeFromThePlant) {
  const auto unit = [](const Simulation& sim, std::string_view name) {
    for (const SignalInfo& signal : sim.signals()) {
      if (signal.name == name) return signal.unit;
    }
    return std::string("?");
  };
  auto arm = Simulation::Create(Preset("paper-arm3", 0.001));
  auto mimo = Simulation::Create(Preset("paper-mimo2", 0.001));
  ASSERT_TRUE(arm.ok() && mimo.ok());
  EXPECT_EQ(unit(**arm, "u"), "N·m");
  EXPECT_EQ(unit(**arm, "s"), "rad/s");
  EXPECT_EQ(unit(**mimo, "u"), "");  // the analytic example is dimensionless
  EXPECT_EQ(unit(**mimo, "q"), "");
  EXPECT_EQ(unit(**mimo, "t"), "s");
}

TEST(Simulation, ErrorIsMeasuredMinusReference) {
  const Trajectory tr = RunToTrajectory(Preset("paper-arm3", 0.01));
  for (std::size_t i = 0; i < Col(tr, "e").size(); ++i) EXPECT_EQ(Col(tr, "e")[i], Col(tr, "q")[i] - Col(tr, "q_ref")[i]);
  EXPECT_DOUBLE_EQ(Col(tr, "q_ref")[1], 0.0);  // 0.5 − 0.5 cos 0
}

TEST(Simulation, HoldsTheControlOverTheControlPeriod) {
  scenarios::Scenario s = Preset("paper-arm3", 0.005);
  s.options.control_period = 10 * s.options.dt;
  const Trajectory tr = RunToTrajectory(s);
  int changes_inside_period = 0, changes_at_ticks = 0;
  for (std::int64_t k = 1; k < tr.size(); ++k) {
    const bool changed = Col(tr, "u")[3 * k] != Col(tr, "u")[3 * (k - 1)];
    (k % 10 == 0 ? changes_at_ticks : changes_inside_period) += changed;
  }
  EXPECT_EQ(changes_inside_period, 0);
  EXPECT_GT(changes_at_ticks, 40);
}

TEST(Simulation, SameScenarioTwiceGivesTheSameBits) {
  const scenarios::Scenario s = Preset("paper-arm3", 0.5);
  auto sim = Simulation::Create(s);
  ASSERT_TRUE(sim.ok());
  Trajectory a, b;
  (*sim)->Run(&a);
  (*sim)->Run(&b);  // the same object again: Run() resets every state
  ExpectBitIdentical(a, b);
  ExpectBitIdentical(a, RunToTrajectory(s));
}

// An externally supplied law (what a Control client's adapter is): here the library's own PD
// law behind the hook, which must give the same bits as the scenario selecting pd.
TEST(Simulation, AnExternallySuppliedLawRunsExactlyLikeTheBuiltInOne) {
  scenarios::Scenario s = Preset("paper-arm3", 0.05);
  s.controller = *scenarios::TunedController("pd", s.name);
  const Trajectory built_in = RunToTrajectory(s);
  auto pd = controllers::Pd::Create(s.controller.params.As<controllers::PdParams>(), 3);
  ASSERT_TRUE(pd.ok()) << pd.status();
  s.controller = scenarios::DefaultController(s.name);  // not built: the supplied law runs
  auto sim = Simulation::Create(s, std::unique_ptr<controllers::Controller>(*std::move(pd)));
  ASSERT_TRUE(sim.ok()) << sim.status();
  Trajectory supplied(**sim);
  EXPECT_EQ((*sim)->Run(&supplied).reason, EndReason::kCompleted);
  ExpectBitIdentical(built_in, supplied);
}

TEST(Simulation, RefusesASuppliedLawOfTheWrongDimension) {
  const scenarios::Scenario s = Preset("paper-arm3", 0.05);
  auto pd = controllers::Pd::Create(controllers::PdParams{}, 2);
  ASSERT_TRUE(pd.ok());
  EXPECT_THAT(std::string(Simulation::Create(s, std::unique_ptr<controllers::Controller>(
                                                    *std::move(pd)))
                              .status()
                              .message()),
              HasSubstr("controller: must have dof 3 (the scene's), got 2"));
}

class Concurrent : public ::testing::TestWithParam<const char*> {};

// Bullet (paper-arm3) and the analytic plant (paper-mimo2) alike: no shared mutable state.
TEST_P(Concurrent, FourConcurrentRunsGiveTheSameBitsAsASerialOne) {
  const scenarios::Scenario s = Preset(GetParam(), 0.3);
  const Trajectory serial = RunToTrajectory(s);
  std::vector<Trajectory> parallel(4);
  {
    std::vector<std::jthread> threads;
    for (Trajectory& tr : parallel) threads.emplace_back([&s, &tr] { tr = RunToTrajectory(s); });
  }
  for (const Trajectory& tr : parallel) ExpectBitIdentical(serial, tr);
}

INSTANTIATE_TEST_SUITE_P(Presets, Concurrent, ::testing::Values("paper-arm3", "paper-mimo2"),
                         [](const ::testing::TestParamInfo<const char*>& test) {
                           return std::string(test.param) == "paper-arm3" ? "Arm" : "Mimo";
                         });

TEST(Simulation, EndsWithDivergedOnANonFiniteControlAndNamesIt) {
  scenarios::Scenario s = Preset("paper-arm3", 0.01);
  // ħ(ζ(0) = 0) = 1, then ζ > 0 and exp(1e300·ζ²) = +Inf: u is not finite at the second step.
  // (A gain that overflows at ζ(0) already is refused when the law is built.)
  auto& p = s.controller.params.As<controllers::ProposedParams>();
  p.zeta0 = 0.0;
  p.nussbaum.a = 1e300;
  RunResult r;
  RunToTrajectory(s, &r);
  EXPECT_EQ(r.reason, EndReason::kDiverged);
  EXPECT_THAT(r.diverged_signal, ::testing::StartsWith("u"));
  EXPECT_THAT(r.detail, HasSubstr("is not finite at t = 1e-05 s"));
  EXPECT_EQ(r.steps, 1);
}

TEST(Simulation, EndsWithDivergedNamingANonFiniteDisturbance) {
  scenarios::Scenario s = Preset("paper-arm3", 0.01);
  s.faults.disturbances[1] = "1/(t-0.005)^0.5";  // NaN before t = 0.005 s
  RunResult r;
  RunToTrajectory(s, &r);
  EXPECT_EQ(r.reason, EndReason::kDiverged);
  EXPECT_EQ(r.diverged_signal, "tau_d2");
  EXPECT_EQ(r.steps, 1);
}

TEST(Simulation, OpenLoopExpressionsSeeTheMeasuredState) {
  scenarios::Scenario s = Preset("paper-arm3", 0.001);
  s.controller = *scenarios::TunedController("open_loop", s.name);
  s.controller.params.As<controllers::OpenLoopParams>().torques = {"10*q1 + dq2", "t", "0"};
  const Trajectory tr = RunToTrajectory(s);
  for (std::int64_t k = 0; k < tr.size(); ++k) {
    EXPECT_DOUBLE_EQ(Col(tr, "u")[3 * k], 10 * Col(tr, "q")[3 * k] + Col(tr, "dq")[3 * k + 1]);
    EXPECT_DOUBLE_EQ(Col(tr, "u")[3 * k + 1], Col(tr, "t")[k]);
  }
}

TEST(Simulation, RefusesEveryBadRunOption) {
  const auto message = [](auto mutate) {
    scenarios::Scenario s = Preset("paper-arm3", 1.0);
    mutate(s.options);
    return std::string(Simulation::Create(s).status().message());
  };
  EXPECT_THAT(message([](auto& o) { o.duration = -1; }), HasSubstr("options.duration: must be > 0"));
  EXPECT_THAT(message([](auto& o) { o.duration = 1.000005; }),
              HasSubstr("options.duration: must be a multiple of dt"));
  EXPECT_THAT(message([](auto& o) { o.max_joint_velocity = 0; }),
              HasSubstr("options.max_joint_velocity: must be > 0"));
  EXPECT_THAT(message([](auto& o) { o.settle_band = std::nan(""); }),
              HasSubstr("options.settle_band: must be finite, got nan"));
  EXPECT_THAT(message([](auto& o) { o.dt = std::numeric_limits<double>::infinity(); }),
              HasSubstr("options.dt: must be finite, got inf"));
}

TEST(Simulation, EndsWithDivergedAndTheReasonWhenJointsRunAway) {
  scenarios::Scenario s = Preset("paper-arm3", 2.0);
  s.controller = *scenarios::TunedController("open_loop", s.name);
  s.controller.params.As<controllers::OpenLoopParams>().torques = {"1e5", "0", "0"};
  RunResult r;
  RunToTrajectory(s, &r);
  EXPECT_EQ(r.reason, EndReason::kDiverged);
  EXPECT_THAT(r.diverged_signal, ::testing::StartsWith("dq"));
  EXPECT_THAT(r.detail, HasSubstr("over the bound 1000 rad/s"));
  EXPECT_LT(r.end_time, 2.0);
  EXPECT_GT(r.steps, 0);

  // The bound in the plant's unit of q̇: 1/s on the analytic MIMO plant (x1 has no unit).
  scenarios::Scenario mimo = Preset("paper-mimo2", 1.0);
  mimo.scene.dq0 = Eigen::Vector2d(0.5, 0.0);
  mimo.options.max_joint_velocity = 0.1;
  RunResult m;
  RunToTrajectory(mimo, &m);
  EXPECT_EQ(m.reason, EndReason::kDiverged);
  EXPECT_THAT(m.detail, HasSubstr(" 1/s is over the bound 0.1 1/s at t = ")) << m.detail;
  EXPECT_THAT(m.detail, ::testing::Not(HasSubstr("rad"))) << m.detail;
}

TEST(Simulation, AnOmittedDq0IsResolvedToZerosOfThePlantsSize) {
  scenarios::Scenario s = Preset("paper-arm3", 0.01);
  s.scene.dq0.resize(0);
  absl::StatusOr<std::unique_ptr<Simulation>> sim = Simulation::Create(s);
  ASSERT_TRUE(sim.ok()) << sim.status();
  // The scenario the run reports (its RunHeader's) carries the zeros it used.
  EXPECT_EQ((*sim)->scenario().scene.dq0, Eigen::Vector3d::Zero());
  RunResult r = (*sim)->Run(nullptr);
  EXPECT_EQ(r.reason, EndReason::kCompleted);
}

TEST(Simulation, AUrdfsElementsReadPastAreOneWarningOfTheRun) {
  scenarios::Scenario s = Preset("panda7-faults", 0.01);
  const scenes::BundledModel* panda = scenes::FindBundledModel("panda");
  ASSERT_NE(panda, nullptr);
  std::string urdf(panda->urdf);
  const std::size_t end = urdf.rfind("</robot>");
  ASSERT_NE(end, std::string::npos);
  urdf.insert(end, "<gazebo/><transmission name=\"t\"/><gazebo reference=\"panda_link1\"/>\n");
  s.scene.arm.model.clear();
  s.scene.arm.urdf = urdf;
  absl::StatusOr<std::unique_ptr<Simulation>> sim = Simulation::Create(s);
  ASSERT_TRUE(sim.ok()) << sim.status();
  EXPECT_THAT((*sim)->warnings(),
              ::testing::Contains(::testing::StartsWith(
                  "urdf: read past, not simulated: 1 <transmission>, 2 <gazebo> (")));
  // The bundled text holds none: no such warning.
  auto bundled = Simulation::Create(Preset("panda7-faults", 0.01));
  ASSERT_TRUE(bundled.ok()) << bundled.status();
  EXPECT_THAT((*bundled)->warnings(),
              ::testing::Not(::testing::Contains(::testing::HasSubstr("read past"))));
}

TEST(Simulation, EndsWithDivergedWhenAFaultProfileIsNotFinite) {
  scenarios::Scenario s = Preset("paper-arm3", 1.0);
  s.faults.actuators[1].segments[0].rho = "1/(t-0.25)^0.5";  // NaN before t = 0.25: sqrt of a negative
  RunResult r;
  RunToTrajectory(s, &r);
  EXPECT_EQ(r.reason, EndReason::kDiverged);
  EXPECT_EQ(r.diverged_signal, "rho2");
  EXPECT_EQ(r.end_time, 0.0);
}

class StopAfter final : public SampleSink {
 public:
  explicit StopAfter(int n) : left_(n) {}
  bool OnSample(const SampleView&) override { return --left_ > 0; }

 private:
  int left_;
};

TEST(Simulation, ASinkThatReturnsFalseCancelsTheRun) {
  auto sim = Simulation::Create(Preset("paper-arm3", 1.0));
  ASSERT_TRUE(sim.ok());
  StopAfter sink(10);
  const RunResult r = (*sim)->Run(&sink);
  EXPECT_EQ(r.reason, EndReason::kCancelled);
  EXPECT_EQ(r.samples, 10);
  EXPECT_EQ(r.steps, 9);
}

TEST(Simulation, TheCancelCallbackIsPolled) {
  auto sim = Simulation::Create(Preset("paper-arm3", 1.0));
  ASSERT_TRUE(sim.ok());
  int polls = 0;
  const RunResult r = (*sim)->Run(nullptr, [&polls] { return ++polls == 3; }, 100);
  EXPECT_EQ(r.reason, EndReason::kCancelled);
  EXPECT_EQ(r.steps, 300);
  EXPECT_DOUBLE_EQ(r.end_time, 0.003);
}

TEST(Simulation, MetricsAgreeWithTheRecordedTrajectory) {
  RunResult r;
  const Trajectory tr = RunToTrajectory(Preset("paper-arm3", 1.0), &r);
  double sum_e2 = 0, max_u = 0;
  for (std::int64_t k = 0; k < tr.size(); ++k) {
    double e2 = 0;
    for (int i = 0; i < 3; ++i) {
      e2 += Col(tr, "e")[3 * k + i] * Col(tr, "e")[3 * k + i];
      max_u = std::max(max_u, std::abs(Col(tr, "u")[3 * k + i]));
    }
    sum_e2 += e2;
  }
  EXPECT_NEAR(*r.metrics.rms_e, std::sqrt(sum_e2 / static_cast<double>(tr.size())), 1e-12);
  EXPECT_DOUBLE_EQ(*r.metrics.max_abs_u, max_u);
  EXPECT_DOUBLE_EQ(*r.metrics.Find("final_zeta"), Col(tr, "zeta").back());
  EXPECT_DOUBLE_EQ(r.fault_time, 5.0);
  EXPECT_FALSE(r.metrics.rms_e_post_fault.has_value());  // the run ends before the fault
}


// A sink that keeps only the last `capacity` samples, regular or tail, in arrival order: what a
// full-rate recording of a run's end holds, without keeping the whole run.
class LastSamples final : public SampleSink {
 public:
  explicit LastSamples(std::size_t capacity) : capacity_(capacity) {}
  void OnStart(std::span<const SignalInfo> signals) override {
    signals_.assign(signals.begin(), signals.end());
  }
  bool OnSample(const SampleView& x) override {
    Keep(x);
    return true;
  }
  void OnTailSample(const SampleView& x) override { Keep(x); }
  const std::deque<std::vector<double>>& rows() const { return rows_; }

 private:
  void Keep(const SampleView& x) {
    std::vector<double> row;
    for (std::size_t c = 0; c < signals_.size(); ++c) {
      row.insert(row.end(), x.values[c], x.values[c] + signals_[c].width);
    }
    rows_.push_back(std::move(row));
    if (rows_.size() > capacity_) rows_.pop_front();
  }
  std::size_t capacity_;
  std::vector<SignalInfo> signals_;
  std::deque<std::vector<double>> rows_;
};

// Trajectory gathers samples in blocks of rows before moving them into its columns: every
// column holds exactly what the sink was given, in order, whether the run's sample count is a
// multiple of the block or not, and when a column is read while the run goes on (after
// Flush(), the reader sees every sample given so far).
class ReadsMidRun final : public SampleSink {
 public:
  ReadsMidRun(Trajectory* into, LastSamples* rows) : into_(into), rows_(rows) {}
  void OnStart(std::span<const SignalInfo> signals) override {
    into_->OnStart(signals);
    rows_->OnStart(signals);
  }
  bool OnSample(const SampleView& x) override {
    into_->OnSample(x);
    rows_->OnSample(x);
    if (++seen_ == 100) {
      into_->Flush();
      seen_at_100_ = into_->size();
    }
    return true;
  }
  void OnEnd() override { into_->OnEnd(); }
  std::int64_t seen_at_100() const { return seen_at_100_; }

 private:
  Trajectory* into_;
  LastSamples* rows_;
  std::int64_t seen_ = 0, seen_at_100_ = -1;
};

TEST(Trajectory, ColumnsHoldEverySampleGivenInOrderReadMidRunOrNot) {
  scenarios::Scenario s = Preset("paper-arm3", 1.0);
  s.options.decimation = 1;
  s.options.duration = 203 * s.options.dt;  // 203 samples: 3 blocks of 64 and 11 rows
  auto sim = Simulation::Create(s);
  ASSERT_TRUE(sim.ok()) << sim.status();
  Trajectory tr(**sim);
  LastSamples rows(1000);
  ReadsMidRun sink(&tr, &rows);
  const RunResult r = (*sim)->Run(&sink);
  ASSERT_EQ(r.samples, 203);
  EXPECT_EQ(sink.seen_at_100(), 100);
  ASSERT_EQ(tr.size(), 203);
  ASSERT_EQ(rows.rows().size(), 203u);
  for (std::size_t k = 0; k < rows.rows().size(); ++k) {
    std::size_t at = 0;
    for (const SignalInfo& signal : tr.signals()) {
      const std::vector<double>& column = Col(tr, signal.name);
      for (int j = 0; j < signal.width; ++j, ++at) {
        ASSERT_EQ(column[k * static_cast<std::size_t>(signal.width) + static_cast<std::size_t>(j)],
                  rows.rows()[k][at])
            << signal.name << " sample " << k;
      }
    }
  }
}

// A finished Trajectory is only read by its const methods: readers on several threads, each
// reading every column at once as the first reads after the run (a read that still moved the
// run's last rows into the columns would race with the others), see what one serial read sees
// and every sample of the run. The run's sample count is not a multiple of the block, so rows
// remain to move at its end. Under the sanitizer build a read that wrote would be caught where
// it grows a column past the capacity reserved for the run while another thread reads it
// (heap-use-after-free); ThreadSanitizer would flag any such write.
TEST(Trajectory, AFinishedTrajectoryReadsTheSameFromSeveralThreadsAtOnce) {
  scenarios::Scenario s = Preset("paper-arm3", 1.0);
  s.options.duration = 203 * s.options.dt;  // 3 blocks of 64 and 11 rows
  auto sim = Simulation::Create(s);
  ASSERT_TRUE(sim.ok()) << sim.status();
  constexpr int kReaders = 4;
  constexpr int kRounds = 20;  // runs, each read concurrently first
  for (int round = 0; round < kRounds; ++round) {
    Trajectory recording(**sim);  // room for exactly the run's samples
    const RunResult r = (*sim)->Run(&recording);
    ASSERT_EQ(r.samples, 203);
    const Trajectory& finished = recording;
    struct Read {
      std::int64_t size{-1};
      std::vector<std::vector<double>> columns;
    };
    std::vector<Read> reads(kReaders);
    std::latch start(kReaders);
    std::vector<std::thread> readers;
    for (int i = 0; i < kReaders; ++i) {
      readers.emplace_back([&finished, &start, &read = reads[static_cast<std::size_t>(i)]] {
        start.arrive_and_wait();
        for (const SignalInfo& signal : finished.signals()) {
          const std::vector<double>* column = finished.column(signal.name);
          read.columns.push_back(column != nullptr ? *column : std::vector<double>{});
        }
        read.size = finished.size();
      });
    }
    for (std::thread& reader : readers) reader.join();
    ASSERT_EQ(finished.size(), 203);
    for (const Read& read : reads) {
      EXPECT_EQ(read.size, 203);
      ASSERT_EQ(read.columns.size(), finished.signals().size());
      for (std::size_t c = 0; c < read.columns.size(); ++c) {
        const SignalInfo& signal = finished.signals()[c];
        const std::vector<double>& serial = Col(finished, signal.name);
        ASSERT_EQ(serial.size(), 203u * static_cast<std::size_t>(signal.width)) << signal.name;
        ASSERT_EQ(read.columns[c].size(), serial.size()) << signal.name << " round " << round;
        EXPECT_EQ(0, std::memcmp(read.columns[c].data(), serial.data(),
                                 serial.size() * sizeof(double)))
            << signal.name << " round " << round;
      }
    }
  }
}

// Row k of a trajectory's divergence tail, every signal's values in record order.
std::vector<double> TailRow(const Trajectory& tr, std::int64_t k) {
  std::vector<double> row;
  for (const SignalInfo& signal : tr.signals()) {
    const std::vector<double>& column = *tr.tail_column(signal.name);
    row.insert(row.end(), column.begin() + k * signal.width,
               column.begin() + (k + 1) * signal.width);
  }
  return row;
}

// paper-arm3 with reversed polarity diverges at t ≈ 5.695 s; its 100th-step samples alone end at
// ζ = 6.27 while the summary says 11.37. The tail carries the last
// 1,000 physics steps and the diverging state at full rate, at every decimation: it ends where
// the run ended, with the ζ the summary reports, and equals, bit for bit, what a decimation-1
// recording of the same run ends with.
class DivergenceTail : public ::testing::TestWithParam<int> {};

TEST_P(DivergenceTail, ADivergedRunEndsWithItsLastStepsAtFullRate) {
  const int decimation = GetParam();
  scenarios::Scenario s = Preset("paper-arm3", 6.0);
  s.options.controllability.alpha = scenarios::AlphaKind::kOff;
  s.faults.polarity = -1.0;
  s.options.decimation = decimation;
  RunResult r;
  const Trajectory tr = RunToTrajectory(s, &r);
  ASSERT_EQ(r.reason, EndReason::kDiverged) << r.detail;
  EXPECT_NEAR(r.end_time, 5.695, 0.005);
  // The last 1,000 steps, then the diverging state.
  ASSERT_GT(r.steps, kDivergenceTailSteps);
  EXPECT_EQ(tr.tail_size(), kDivergenceTailSteps + 1);
  EXPECT_EQ(r.tail_samples, tr.tail_size());
  const std::vector<double>& t = *tr.tail_column("t");
  // Spacing dt, ending at the divergence time. Where samples are closer than 1,000 steps it
  // reaches back over the last ones (10 of them at decimation 100).
  if (decimation < kDivergenceTailSteps) {
    EXPECT_LE(t.front(), Col(tr, "t").back());
  }
  for (std::size_t k = 1; k < t.size(); ++k) EXPECT_NEAR(t[k] - t[k - 1], s.options.dt, 1e-12);
  EXPECT_EQ(t.back(), r.end_time);
  EXPECT_NEAR(t.front(), r.end_time - static_cast<double>(tr.tail_size() - 1) * s.options.dt,
              1e-9);
  EXPECT_EQ(r.samples, tr.size());
  // ζ at the end of the tail is the summary's; the regular samples end far below it.
  const double final_zeta = *r.metrics.Find("final_zeta");
  EXPECT_EQ(tr.tail_column("zeta")->back(), final_zeta);
  EXPECT_GT(final_zeta, 11.0);
  EXPECT_LT(Col(tr, "zeta").back(), 7.0);
  // The tail's envelopes are its one step: u itself.
  EXPECT_EQ(*tr.tail_column("u_min"), *tr.tail_column("u"));
  EXPECT_EQ(*tr.tail_column("u_a_max"), *tr.tail_column("u_a"));

  // The same run at decimation 1: every step a regular sample, the diverging state its tail.
  s.options.decimation = 1;
  auto every = Simulation::Create(s);
  ASSERT_TRUE(every.ok());
  LastSamples last(static_cast<std::size_t>(tr.tail_size()));
  const RunResult r1 = (*every)->Run(&last);
  ASSERT_EQ(r1.reason, EndReason::kDiverged);
  EXPECT_EQ(r1.tail_samples, 1);  // nothing else to add: every step was sent
  EXPECT_EQ(r1.end_time, r.end_time);
  ASSERT_EQ(static_cast<std::int64_t>(last.rows().size()), tr.tail_size());
  for (std::int64_t k = 0; k < tr.tail_size(); ++k) {
    const std::vector<double> want = last.rows()[static_cast<std::size_t>(k)];
    const std::vector<double> got = TailRow(tr, k);
    ASSERT_EQ(got.size(), want.size());
    EXPECT_EQ(0, std::memcmp(got.data(), want.data(), got.size() * sizeof(double))) << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Decimations, DivergenceTail, ::testing::Values(100, 5000));

// A divergence inside the first decimation window (fewer than 1,000 steps): the tail holds every
// step from step 0, then the diverging state.
TEST(Simulation, ADivergenceInTheFirstWindowHasEveryLaterStepInItsTail) {
  scenarios::Scenario s = Preset("paper-arm3", 1.0);
  s.options.decimation = 1000;
  s.options.max_joint_velocity = 1e-3;
  RunResult r;
  const Trajectory tr = RunToTrajectory(s, &r);
  ASSERT_EQ(r.reason, EndReason::kDiverged);
  ASSERT_LT(r.steps, 1000);
  EXPECT_EQ(tr.size(), 1);
  // Steps 0 .. steps−1, then the state at t = steps·dt.
  EXPECT_EQ(tr.tail_size(), r.steps + 1);
  EXPECT_EQ(tr.tail_column("t")->front(), 0.0);
  EXPECT_EQ(tr.tail_column("t")->back(), r.end_time);
  // The diverging state is the one over the bound.
  const std::vector<double>& dq = *tr.tail_column("dq");
  const double* last_dq = dq.data() + dq.size() - 3;
  EXPECT_GT(std::max({std::abs(last_dq[0]), std::abs(last_dq[1]), std::abs(last_dq[2])}),
            s.options.max_joint_velocity);
}

TEST(Simulation, ACompletedOrUnrecordedRunHasNoTail) {
  scenarios::Scenario s = Preset("paper-arm3", 0.05);
  s.options.decimation = 100;
  RunResult r;
  const Trajectory tr = RunToTrajectory(s, &r);
  ASSERT_EQ(r.reason, EndReason::kCompleted);
  EXPECT_EQ(tr.tail_size(), 0);
  EXPECT_EQ(r.tail_samples, 0);
  // Without a sink a diverged run keeps no ring and gives no tail.
  s.options.max_joint_velocity = 1e-3;
  auto sim = Simulation::Create(s);
  ASSERT_TRUE(sim.ok());
  const RunResult unrecorded = (*sim)->Run(nullptr);
  ASSERT_EQ(unrecorded.reason, EndReason::kDiverged);
  EXPECT_EQ(unrecorded.tail_samples, 0);
}

// Keeping the ring changes nothing the run computes: a decimated run's regular samples and its
// metrics are those it had without a tail (the same run unrecorded, and a sample for sample
// comparison with decimation 1 on the sampled steps).
TEST(Simulation, TheTailLeavesTheRunsSamplesAndMetricsAsTheyWere) {
  scenarios::Scenario s = Preset("paper-arm3", 0.2);
  s.options.decimation = 100;
  RunResult recorded;
  const Trajectory tr = RunToTrajectory(s, &recorded);
  auto sim = Simulation::Create(s);
  ASSERT_TRUE(sim.ok());
  const RunResult bare = (*sim)->Run(nullptr);
  ASSERT_EQ(recorded.metrics.Named().size(), bare.metrics.Named().size());
  for (std::size_t i = 0; i < bare.metrics.Named().size(); ++i) {
    EXPECT_EQ(recorded.metrics.Named()[i], bare.metrics.Named()[i]);
  }
  s.options.decimation = 1;
  const Trajectory every = RunToTrajectory(s);
  for (std::int64_t k = 0; k < tr.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(Col(tr, "q")[3 * k + i], Col(every, "q")[3 * (100 * k) + i]);
      EXPECT_EQ(Col(tr, "u")[3 * k + i], Col(every, "u")[3 * (100 * k) + i]);
    }
  }
}

// With options.controllability.alpha on, λ*_m(t) and λ*_M(t) are signals of the
// run, after the loop's and before the law's; every control tick is a sample at decimation 1
// with control_period = dt, so their extremes over the samples are the metrics'.
TEST(Simulation, RecordsTheControllabilityEigenvaluesWhenAlphaIsOn) {
  scenarios::Scenario s = Preset("paper-arm3", 0.3);
  s.options.control_period = 0;
  s.options.controllability.alpha = scenarios::AlphaKind::kIdentity;
  RunResult r;
  const Trajectory tr = RunToTrajectory(s, &r);
  ASSERT_EQ(r.reason, EndReason::kCompleted);
  ASSERT_EQ(tr.signals().size(), std::size(kLoopSignals) + 2 + 4);  // + s, ζ, θ̂, ħ
  EXPECT_EQ(tr.signals()[std::size(kLoopSignals)].name, "controllability_lambda_min");
  EXPECT_EQ(tr.signals()[std::size(kLoopSignals) + 1].name, "controllability_lambda_max");
  EXPECT_EQ(tr.signals()[std::size(kLoopSignals) + 2].name, "s");
  const std::vector<double>& low = Col(tr, "controllability_lambda_min");
  const std::vector<double>& high = Col(tr, "controllability_lambda_max");
  ASSERT_EQ(static_cast<std::int64_t>(low.size()), tr.size());
  for (std::size_t k = 0; k < low.size(); ++k) {
    ASSERT_TRUE(std::isfinite(low[k])) << k;
    EXPECT_LE(low[k], high[k]);
  }
  ASSERT_TRUE(r.metrics.controllability_lambda_min.has_value());
  EXPECT_EQ(*std::min_element(low.begin(), low.end()), *r.metrics.controllability_lambda_min);
  EXPECT_EQ(*std::max_element(high.begin(), high.end()), *r.metrics.controllability_lambda_max);
  // Independently: at t = 0 with α = I, ρ = I (no fault yet), b = +1, the matrix is 2·M⁻¹(q0),
  // whose eigenvalues are 2 / the eigenvalues of M(q0); they are positive.
  EXPECT_GT(low.front(), 0.0);

  // With a control period of 10 steps, each sample holds the value of its last tick.
  s.options.control_period = 10 * s.options.dt;
  RunResult held;
  const Trajectory by10 = RunToTrajectory(s, &held);
  const std::vector<double>& low10 = Col(by10, "controllability_lambda_min");
  for (std::size_t k = 0; k + 10 <= low10.size(); k += 10) {
    for (std::size_t j = 1; j < 10; ++j) EXPECT_EQ(low10[k + j], low10[k]) << k + j;
  }
  EXPECT_EQ(*std::min_element(low10.begin(), low10.end()),
            *held.metrics.controllability_lambda_min);
}

TEST(Simulation, RecordsNoControllabilitySignalsWhenAlphaIsOff) {
  scenarios::Scenario s = Preset("paper-arm3", 0.01);
  s.options.controllability.alpha = scenarios::AlphaKind::kOff;
  const Trajectory tr = RunToTrajectory(s);
  EXPECT_EQ(tr.column("controllability_lambda_min"), nullptr);
  EXPECT_EQ(tr.column("controllability_lambda_max"), nullptr);
  EXPECT_EQ(tr.signals().size(), std::size(kLoopSignals) + 4);
}

// ---- Plant events ---------------------------------------------------------------------------

scenes::PayloadSpec TipPayload(double t) {
  return scenes::PayloadSpec{.t = t, .mass = 0.8, .com = Eigen::Vector3d(1.0, 0.0, 0.0),
                             .inertia = Eigen::Vector3d(0.004, 0.004, 0.004).asDiagonal()};
}

// The event applies before the step at its time: the samples up to that step are the run
// without it bit for bit, the next ones differ; a second Run() of the same simulation starts
// from the arm as built again.
TEST(Simulation, APayloadEventChangesThePlantFromItsStepOn) {
  const scenarios::Scenario plain = Preset("paper-arm3", 0.01);  // 1000 steps of 1e-5 s
  scenarios::Scenario loaded = plain;
  loaded.scene.payloads = {TipPayload(0.005)};                   // before step 500
  const Trajectory without = RunToTrajectory(plain);
  auto sim = Simulation::Create(loaded);
  ASSERT_TRUE(sim.ok()) << sim.status();
  EXPECT_THAT((*sim)->warnings(), testing::Contains(HasSubstr(
                                      "scene.payloads[0]: at t = 0.005 s the last link takes a "
                                      "0.8 kg payload")));
  Trajectory with(**sim), again(**sim);
  (*sim)->Run(&with);
  (*sim)->Run(&again);
  ExpectBitIdentical(with, again);
  for (const char* name : {"q", "dq"}) {
    const std::vector<double>& a = Col(without, name);
    const std::vector<double>& b = Col(with, name);
    ASSERT_EQ(a.size(), b.size());
    const std::size_t m = 3, first_changed = 501;  // q of sample 501 is after the loaded step
    EXPECT_TRUE(std::equal(a.begin(), a.begin() + first_changed * m, b.begin())) << name;
    EXPECT_NE(std::vector<double>(a.begin() + first_changed * m, a.end()),
              std::vector<double>(b.begin() + first_changed * m, b.end()))
        << name;
  }
}

// A payload from t = 0 runs as the arm built with the combined last link from the start (its
// mass, COM and parallel-axis inertia written out by hand): the same trajectory up to rounding.
TEST(Simulation, APayloadFromTheStartRunsAsTheArmBuiltWithIt) {
  scenarios::Scenario loaded = Preset("paper-arm3", 0.01);
  scenarios::Scenario built = loaded;
  loaded.scene.payloads = {TipPayload(0.0)};
  scenes::LinkSpec& last = built.scene.arm.links[2];
  const double m = last.mass, lc = last.com_offset, mp = 0.8;
  const double c = (m * lc + mp * 1.0) / (m + mp);
  const double shift = m * (lc - c) * (lc - c) + mp * (1.0 - c) * (1.0 - c);
  last.mass = m + mp;
  last.com_offset = c;
  last.inertia_diag += Eigen::Vector3d(0.004, 0.004 + shift, 0.004 + shift);
  const Trajectory a = RunToTrajectory(loaded);
  const Trajectory b = RunToTrajectory(built);
  const std::vector<double>& qa = Col(a, "q");
  const std::vector<double>& qb = Col(b, "q");
  ASSERT_EQ(qa.size(), qb.size());
  for (std::size_t i = 0; i < qa.size(); ++i) EXPECT_NEAR(qa[i], qb[i], 1e-10) << i;
}

TEST(Simulation, RefusesBadPayloadsAndPayloadsOnTheAnalyticPlant) {
  scenarios::Scenario mimo = Preset("paper-mimo2", 0.01);
  mimo.scene.payloads = {TipPayload(1.0)};
  const absl::Status refused = Simulation::Create(mimo).status();
  EXPECT_EQ(refused.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.message()),
              HasSubstr("scene.payloads: payload events need an arm scene"));
  struct Case {
    std::function<void(scenes::PayloadSpec&)> edit;
    std::string message;
  };
  const Case cases[] = {
      {[](scenes::PayloadSpec& p) { p.mass = 0.0; }, "scene.payloads[1].mass: must be > 0, got 0"},
      {[](scenes::PayloadSpec& p) { p.t = -1.0; }, "scene.payloads[1].t: must be >= 0, got -1"},
      {[](scenes::PayloadSpec& p) { p.t = 0.1; },
       "scene.payloads[1].t: must be >= payloads[0].t = 0.5 (events in time order), got 0.1"},
      {[](scenes::PayloadSpec& p) { p.inertia(0, 1) = p.inertia(1, 0) = 0.01; },
       "scene.payloads[1].inertia: must be positive definite (every eigenvalue > 0), got "
       "eigenvalues (-0.00"},
      {[](scenes::PayloadSpec& p) { p.com.y() = std::nan(""); },
       "scene.payloads[1].com.y: must be finite, got nan"},
  };
  for (const Case& c : cases) {
    scenarios::Scenario s = Preset("paper-arm3", 0.01);
    scenes::PayloadSpec bad = TipPayload(0.7);
    c.edit(bad);
    s.scene.payloads = {TipPayload(0.5), bad};
    const absl::Status status = Simulation::Create(s).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << c.message;
    EXPECT_THAT(std::string(status.message()), HasSubstr(c.message));
  }
}

// The scenario's params are constants of every expression of the run: ρ written with a parameter
// runs as ρ written with its value, bit for bit; an unknown name is refused naming the known.
TEST(Simulation, ExpressionsReadTheScenariosParamsByName) {
  scenarios::Scenario literal = Preset("paper-arm3", 0.002);
  scenarios::Scenario named = literal;
  named.params = {{"rho_after", 0.2}, {"amp", 0.05}};
  named.faults.actuators[1].segments[0].rho = "0.9+(2*amp)*sin(t)";
  literal.faults.actuators[1].segments[0].rho = "0.9+(2*0.05)*sin(t)";
  named.reference.kind = literal.reference.kind = scenes::ReferenceSpec::Kind::kExpression;
  literal.reference.positions = {"0.5", "0.5", "0.5"};
  named.reference.positions = {"0.5", "0.5", "rho_after+0.3"};
  literal.reference.positions[2] = "0.2+0.3";
  for (scenarios::Scenario* s : {&literal, &named}) {
    s->reference.velocities = {"0", "0", "0"};
    s->reference.accelerations = {"0", "0", "0"};
  }
  ExpectBitIdentical(RunToTrajectory(literal), RunToTrajectory(named));
  named.faults.disturbances[0] = "amps*dq1";
  EXPECT_THAT(std::string(Simulation::Create(named).status().message()),
              HasSubstr("faults.disturbances[0]: unknown variable 'amps' (known: t, q1..q3, "
                        "dq1..dq3; parameters: amp, rho_after)"));
}

// A PD law that answers from outside: not ready() at a tick until the test says its answer
// came. It records what each compute() was shown.
class AnsweredPd final : public controllers::Controller {
 public:
  explicit AnsweredPd(int m) : pd_(*controllers::Pd::Create(controllers::PdParams{}, m)) {}
  int dof() const override { return pd_->dof(); }
  void reset() override { pd_->reset(); }
  void compute(const controllers::ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
               std::span<double> states) override {
    answered = false;
    shown_t.push_back(in.t);
    shown_q.push_back(in.q);
    pd_->compute(in, h, u, states);
  }
  bool ready() const override { return answered; }
  bool answered{false};
  std::vector<double> shown_t;
  std::vector<Eigen::VectorXd> shown_q;

 private:
  std::unique_ptr<controllers::Pd> pd_;
};

// Run() in pieces (Begin, Advance in stretches of 13 steps, stopping at every tick until the
// law is answered, Finish) against Run() in one go: the same samples and metrics bit for bit,
// a stop at every control tick with the input the law is then shown.
TEST(Simulation, AdvancedInPiecesItGivesRunsBitsAndStopsAtEveryTickItsLawAwaits) {
  scenarios::Scenario s = Preset("paper-arm3", 0.02);
  s.options.control_period = 3e-4;  // 30 steps
  s.options.decimation = 7;         // samples held over windows that straddle the stops
  const int m = 3;

  auto whole_law = std::make_unique<AnsweredPd>(m);
  auto whole = Simulation::Create(s, std::move(whole_law));
  ASSERT_TRUE(whole.ok()) << whole.status();
  Trajectory expected(**whole);
  const RunResult expected_result = (*whole)->Run(&expected);

  auto law = std::make_unique<AnsweredPd>(m);
  AnsweredPd& answered = *law;
  auto pieces = Simulation::Create(s, std::move(law));
  ASSERT_TRUE(pieces.ok()) << pieces.status();
  Trajectory got(**pieces);
  (*pieces)->Begin(&got);
  std::vector<double> awaited_t;
  std::vector<Eigen::VectorXd> awaited_q;
  int stretches = 0;
  for (;;) {
    const Simulation::Progress progress = (*pieces)->Advance(13);
    if (progress == Simulation::Progress::kEnded) break;
    ++stretches;
    if (progress == Simulation::Progress::kAwaitingLaw) {
      const controllers::ControlInput in = (*pieces)->awaited_input();
      awaited_t.push_back(in.t);
      awaited_q.push_back(in.q);
      // Asked again before the answer, it stays where it is.
      EXPECT_EQ((*pieces)->Advance(13), Simulation::Progress::kAwaitingLaw);
      answered.answered = true;
    }
  }
  const RunResult result = (*pieces)->Finish();

  ExpectBitIdentical(expected, got);
  EXPECT_EQ(result.reason, expected_result.reason);
  EXPECT_EQ(result.steps, expected_result.steps);
  EXPECT_EQ(result.samples, expected_result.samples);
  EXPECT_EQ(result.metrics.Named(), expected_result.metrics.Named());
  // 2000 steps, a tick every 30: 67 ticks, each awaited with what compute() was then shown.
  EXPECT_EQ(awaited_t.size(), 67u);
  EXPECT_EQ(awaited_t, answered.shown_t);
  ASSERT_EQ(awaited_q.size(), answered.shown_q.size());
  for (std::size_t i = 0; i < awaited_q.size(); ++i) EXPECT_EQ(awaited_q[i], answered.shown_q[i]);
  for (std::size_t i = 0; i < awaited_t.size(); ++i) {
    EXPECT_EQ(awaited_t[i], static_cast<double>(30 * i) * 1e-5);
  }
  EXPECT_GT(stretches, 2000 / 13);  // budget stops as well as ticks
}

}  // namespace
}  // namespace armbench::sim
