#include "scenes/fault_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <cstdint>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"

namespace armbench::scenes::alloc_count {
extern std::atomic<long long> g_new_calls;  // expression_test.cc
}  // namespace armbench::scenes::alloc_count

namespace armbench::scenes {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr double kInf = std::numeric_limits<double>::infinity();

// The jump fault of the Section IV example, written out here from the paper (not the preset).
FaultScenarioSpec PaperMimoFaults(double polarity) {
  FaultScenarioSpec f;
  f.polarity = polarity;
  f.actuators = {
      {{{0.0, 3.0, "0.9+0.1*sin(t)", "0.02*tanh(2*t)"},
        {3.0, kInf, "0.8+0.2*sin(t)", "0.02*tanh(2*t)"}}},
      {{{0.0, 3.0, "1-0.2*tanh(t)", "0.02*cos(3*t)"}, {3.0, kInf, "0.2", "0.02*cos(3*t)"}}},
  };
  return f;
}

std::unique_ptr<FaultModel> CreateOrDie(const FaultScenarioSpec& spec, int m) {
  absl::StatusOr<std::unique_ptr<FaultModel>> model = FaultModel::Create(spec, m);
  EXPECT_TRUE(model.ok()) << model.status();
  return model.ok() ? *std::move(model) : nullptr;
}

std::string CreateError(const FaultScenarioSpec& spec, int m) {
  absl::StatusOr<std::unique_ptr<FaultModel>> model = FaultModel::Create(spec, m);
  if (model.ok()) return "(created)";
  EXPECT_EQ(model.status().code(), absl::StatusCode::kInvalidArgument);
  return std::string(model.status().message());
}

struct Applied {
  bool ok;
  Eigen::VectorXd ua, rho;
  std::string bad;
};

Applied ApplyAt(FaultModel& model, double t, const Eigen::VectorXd& u) {
  const Eigen::Index m = u.size();
  Applied a{false, Eigen::VectorXd::Zero(m), Eigen::VectorXd::Zero(m), ""};
  const auto bad =
      model.Apply(t, Eigen::VectorXd::Zero(m), Eigen::VectorXd::Zero(m), u, a.ua, a.rho);
  a.ok = !bad.has_value();
  if (bad) a.bad = bad->name();
  return a;
}

TEST(FaultModelTest, PaperRhoAndEpsilonBeforeTheJump) {
  auto model = CreateOrDie(PaperMimoFaults(1.0), 2);
  ASSERT_NE(model, nullptr);
  const Eigen::Vector2d u(1.5, -2.0);
  for (double t : {0.0, 1.0, 2.9999}) {
    const Applied a = ApplyAt(*model, t, u);
    ASSERT_TRUE(a.ok) << a.bad;
    const double rho1 = 0.9 + 0.1 * std::sin(t), rho2 = 1.0 - 0.2 * std::tanh(t);
    const double eps1 = 0.02 * std::tanh(2 * t), eps2 = 0.02 * std::cos(3 * t);
    EXPECT_NEAR(a.rho[0], rho1, 1e-15) << "t = " << t;
    EXPECT_NEAR(a.rho[1], rho2, 1e-15) << "t = " << t;
    EXPECT_NEAR(a.ua[0], rho1 * 1.5 + eps1, 1e-15) << "t = " << t;
    EXPECT_NEAR(a.ua[1], rho2 * -2.0 + eps2, 1e-15) << "t = " << t;
  }
}

TEST(FaultModelTest, PaperRhoJumpsAtThreeSeconds) {
  auto model = CreateOrDie(PaperMimoFaults(1.0), 2);
  ASSERT_NE(model, nullptr);
  const Eigen::Vector2d u(1.5, -2.0);
  for (double t : {3.0, 4.0, 12.5}) {
    const Applied a = ApplyAt(*model, t, u);
    ASSERT_TRUE(a.ok) << a.bad;
    const double rho1 = 0.8 + 0.2 * std::sin(t), rho2 = 0.2;
    EXPECT_NEAR(a.rho[0], rho1, 1e-15) << "t = " << t;
    EXPECT_DOUBLE_EQ(a.rho[1], rho2) << "t = " << t;
    EXPECT_NEAR(a.ua[0], rho1 * 1.5 + 0.02 * std::tanh(2 * t), 1e-15) << "t = " << t;
    EXPECT_NEAR(a.ua[1], rho2 * -2.0 + 0.02 * std::cos(3 * t), 1e-15) << "t = " << t;
  }
  // Just before the jump ρ2 is still 1 − 0.2 tanh t ≈ 0.801, far from 0.2.
  EXPECT_NEAR(ApplyAt(*model, 3.0 - 1e-9, u).rho[1], 1.0 - 0.2 * std::tanh(3.0), 1e-9);
}

TEST(FaultModelTest, RhoAloneIsWhatApplyUses) {
  auto model = CreateOrDie(PaperMimoFaults(-1.0), 2);
  ASSERT_NE(model, nullptr);
  Eigen::VectorXd rho(2);
  for (double t : {0.5, 2.999, 3.0, 7.0}) {
    model->Rho(t, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), rho);
    const Applied a = ApplyAt(*model, t, Eigen::Vector2d(1.5, -2.0));
    EXPECT_EQ(rho[0], a.rho[0]) << "t = " << t;
    EXPECT_EQ(rho[1], a.rho[1]) << "t = " << t;
  }
}

TEST(FaultModelTest, NegativePolarityFlipsTheControlButNotTheBias) {
  auto plus = CreateOrDie(PaperMimoFaults(1.0), 2);
  auto minus = CreateOrDie(PaperMimoFaults(-1.0), 2);
  ASSERT_NE(plus, nullptr);
  ASSERT_NE(minus, nullptr);
  const Eigen::Vector2d u(0.7, 1.3);
  const double t = 1.7;
  const Applied p = ApplyAt(*plus, t, u);
  const Applied n = ApplyAt(*minus, t, u);
  ASSERT_TRUE(p.ok && n.ok);
  const Eigen::Vector2d eps(0.02 * std::tanh(2 * t), 0.02 * std::cos(3 * t));
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(n.ua[i], -p.rho[i] * u[i] + eps[i], 1e-15);
    EXPECT_NEAR(p.ua[i] - eps[i], -(n.ua[i] - eps[i]), 1e-15);
    EXPECT_DOUBLE_EQ(n.rho[i], p.rho[i]);  // ρ itself stays positive
  }
}

TEST(FaultModelTest, SaturationClampsActuatorOutput) {
  FaultScenarioSpec spec;
  spec.saturation_limits = {2.0};  // one limit for all
  auto same = CreateOrDie(spec, 3);
  ASSERT_NE(same, nullptr);
  Applied a = ApplyAt(*same, 0.0, Eigen::Vector3d(5.0, -5.0, 1.0));
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.ua, Eigen::Vector3d(2.0, -2.0, 1.0));

  spec.saturation_limits = {1.0, 10.0, 0.5};  // one per actuator
  auto each = CreateOrDie(spec, 3);
  ASSERT_NE(each, nullptr);
  a = ApplyAt(*each, 0.0, Eigen::Vector3d(-3.0, 3.0, 0.75));
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.ua, Eigen::Vector3d(-1.0, 3.0, 0.5));
}

TEST(FaultModelTest, ActuatorIsHealthyOutsideItsSegments) {
  FaultScenarioSpec spec;
  spec.actuators = {{{{1.0, 2.0, "0.5", "0.25"}}}, {}};
  auto model = CreateOrDie(spec, 2);
  ASSERT_NE(model, nullptr);
  const Eigen::Vector2d u(2.0, 3.0);
  // Forward in time, then back (as after a reset): the segment cursor must follow both ways.
  const struct {
    double t;
    double rho1, ua1;
  } cases[] = {{0.5, 1.0, 2.0}, {1.0, 0.5, 1.25}, {1.5, 0.5, 1.25}, {2.0, 1.0, 2.0},
               {7.0, 1.0, 2.0}, {1.2, 0.5, 1.25}, {0.0, 1.0, 2.0},  {1.9, 0.5, 1.25}};
  for (const auto& c : cases) {
    const Applied a = ApplyAt(*model, c.t, u);
    ASSERT_TRUE(a.ok);
    EXPECT_DOUBLE_EQ(a.rho[0], c.rho1) << "t = " << c.t;
    EXPECT_DOUBLE_EQ(a.ua[0], c.ua1) << "t = " << c.t;
    EXPECT_DOUBLE_EQ(a.rho[1], 1.0) << "t = " << c.t;  // no segments: always healthy
    EXPECT_DOUBLE_EQ(a.ua[1], 3.0) << "t = " << c.t;
  }
}

TEST(FaultModelTest, NoActuatorsMeansAllHealthy) {
  auto model = CreateOrDie(FaultScenarioSpec{}, 3);
  ASSERT_NE(model, nullptr);
  const Applied a = ApplyAt(*model, 4.0, Eigen::Vector3d(1.0, -2.0, 3.0));
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.ua, Eigen::Vector3d(1.0, -2.0, 3.0));
  EXPECT_EQ(a.rho, Eigen::Vector3d::Ones());
}

TEST(FaultModelTest, SegmentsListedOutOfOrderAreAccepted) {
  FaultScenarioSpec spec;
  spec.actuators = {{{{2.0, kInf, "0.3", "0"}, {0.0, 2.0, "0.6", "0"}}}};
  auto model = CreateOrDie(spec, 1);
  ASSERT_NE(model, nullptr);
  EXPECT_DOUBLE_EQ(ApplyAt(*model, 1.0, Eigen::VectorXd::Ones(1)).rho[0], 0.6);
  EXPECT_DOUBLE_EQ(ApplyAt(*model, 2.5, Eigen::VectorXd::Ones(1)).rho[0], 0.3);
  EXPECT_DOUBLE_EQ(model->first_fault_time(), 2.0);
}

TEST(FaultModelTest, FaultExpressionsMaySeeTheState) {
  FaultScenarioSpec spec;
  spec.actuators = {{{{0.0, kInf, "1-0.1*q1", "0.01*dq1"}}}};
  auto model = CreateOrDie(spec, 1);
  ASSERT_NE(model, nullptr);
  Eigen::VectorXd ua(1), rho(1);
  ASSERT_FALSE(model->Apply(0.0, Eigen::VectorXd::Constant(1, 2.0),
                            Eigen::VectorXd::Constant(1, 3.0), Eigen::VectorXd::Constant(1, 10.0),
                            ua, rho)
                   .has_value());
  EXPECT_DOUBLE_EQ(rho[0], 0.8);
  EXPECT_DOUBLE_EQ(ua[0], 0.8 * 10.0 + 0.03);
}

TEST(FaultModelTest, OverlappingSegmentsAreRefused) {
  FaultScenarioSpec spec;
  spec.actuators = {{}, {{{0.0, 3.0, "1", "0"}, {2.0, 5.0, "0.5", "0"}}}};
  const std::string err = CreateError(spec, 2);
  EXPECT_EQ(err,
            "faults.actuators[1].segments[1]: [2, 5) overlaps faults.actuators[1].segments[0] "
            "[0, 3)");
}

TEST(FaultModelTest, OverlapErrorsPrintTimesThatDifferAsDifferent) {
  // Six significant digits would print both of these as "[1, 2)".
  FaultScenarioSpec spec;
  spec.actuators = {{{{0.0, 1.0000001, "1", "0"}, {1.0000000999, 2.0, "0.5", "0"}}}};
  EXPECT_EQ(CreateError(spec, 1),
            "faults.actuators[0].segments[1]: [1.0000000999, 2) overlaps "
            "faults.actuators[0].segments[0] [0, 1.0000001)");
}

TEST(FaultModelTest, BadSegmentTimesAreRefused) {
  FaultScenarioSpec spec;
  spec.actuators = {{{{-1.0, 2.0, "1", "0"}}}};
  EXPECT_THAT(CreateError(spec, 1), StartsWith("faults.actuators[0].segments[0].t_start: must be >= 0"));
  spec.actuators = {{{{2.0, 2.0, "1", "0"}}}};
  EXPECT_THAT(CreateError(spec, 1), StartsWith("faults.actuators[0].segments[0].t_end: must be > t_start"));
  spec.actuators = {{{{0.0, std::nan(""), "1", "0"}}}};
  EXPECT_THAT(CreateError(spec, 1), StartsWith("faults.actuators[0].segments[0].t_end: must be finite, got nan"));
}

TEST(FaultModelTest, PolarityOtherThanPlusOrMinusOneIsRefused) {
  FaultScenarioSpec spec;
  spec.polarity = 0.5;
  EXPECT_EQ(CreateError(spec, 2), "faults.polarity: must be +1 or -1, got 0.5");
  spec.polarity = 0.0;
  EXPECT_EQ(CreateError(spec, 2), "faults.polarity: must be +1 or -1, got 0");
}

TEST(FaultModelTest, DimensionMismatchesAreRefusedNamingTheField) {
  FaultScenarioSpec spec;
  spec.actuators.resize(3);
  EXPECT_THAT(CreateError(spec, 7),
              StartsWith("faults.actuators: 3 actuators for a 7-joint plant"));

  spec = {};
  spec.disturbances = {"0", "0"};
  EXPECT_THAT(CreateError(spec, 3),
              StartsWith("faults.disturbances: 2 expressions for a 3-joint plant"));

  spec = {};
  spec.saturation_limits = {1.0, 2.0};
  EXPECT_THAT(CreateError(spec, 3),
              StartsWith("faults.saturation_limits: 2 limits for a 3-joint plant"));

  spec.saturation_limits = {1.0, 0.0, 2.0};
  EXPECT_EQ(CreateError(spec, 3), "faults.saturation_limits[1]: must be > 0, got 0");
  spec.saturation_limits = {kInf};
  EXPECT_EQ(CreateError(spec, 3), "faults.saturation_limits[0]: must be finite, got inf");
}

TEST(FaultModelTest, ExpressionErrorsNameTheSegmentField) {
  FaultScenarioSpec spec = PaperMimoFaults(1.0);
  spec.actuators[1].segments[0].rho = "1-0.2*tanh(x)";
  EXPECT_EQ(CreateError(spec, 2),
            "faults.actuators[1].segments[0].rho: unknown variable 'x' (known: t, q1, q2, dq1, dq2)");

  spec = PaperMimoFaults(1.0);
  spec.actuators[0].segments[1].epsilon = "0.02*tanh(2*t";
  EXPECT_THAT(CreateError(spec, 2), StartsWith("faults.actuators[0].segments[1].epsilon: "));

  spec = PaperMimoFaults(1.0);
  spec.disturbances = {"0.05*q1*dq1*sin(t)", "0.05*q2*dq2*sin("};
  EXPECT_THAT(CreateError(spec, 2), StartsWith("faults.disturbances[1]: "));
}

TEST(FaultModelTest, NonFiniteRhoEpsilonOrOutputIsReportedByName) {
  FaultScenarioSpec spec;
  spec.actuators = {{}, {{{0.0, kInf, "1/(t-1)", "0"}}}};
  auto pole = CreateOrDie(spec, 2);
  ASSERT_NE(pole, nullptr);
  EXPECT_TRUE(ApplyAt(*pole, 0.5, Eigen::Vector2d(1, 1)).ok);
  Applied a = ApplyAt(*pole, 1.0, Eigen::Vector2d(1, 1));
  EXPECT_FALSE(a.ok);
  EXPECT_EQ(a.bad, "rho2");

  spec.actuators = {{{{0.0, kInf, "1", "sqrt(-1)"}}}, {}};
  auto root = CreateOrDie(spec, 2);
  ASSERT_NE(root, nullptr);
  a = ApplyAt(*root, 0.0, Eigen::Vector2d(1, 1));
  EXPECT_FALSE(a.ok);
  EXPECT_EQ(a.bad, "epsilon1");

  // An infinite control is reported, not clamped into a finite one by the saturation.
  spec = {};
  spec.saturation_limits = {5.0};
  auto sat = CreateOrDie(spec, 3);
  ASSERT_NE(sat, nullptr);
  a = ApplyAt(*sat, 0.0, Eigen::Vector3d(0.0, 0.0, kInf));
  EXPECT_FALSE(a.ok);
  EXPECT_EQ(a.bad, "ua3");
}

// (The presets' faults: tests/scenarios/presets_test.cc.)
TEST(FaultModelTest, FirstFaultTimeIsTheEarliestSwitch) {
  auto mimo_faults = CreateOrDie(PaperMimoFaults(1.0), 2);
  ASSERT_NE(mimo_faults, nullptr);
  EXPECT_DOUBLE_EQ(mimo_faults->first_fault_time(), 3.0);

  EXPECT_EQ(CreateOrDie(FaultScenarioSpec{}, 2)->first_fault_time(), kInf);
  FaultScenarioSpec spec;
  spec.actuators = {{{{0.0, kInf, "0.5", "0"}}}};  // faulty from the start, never switches
  EXPECT_EQ(CreateOrDie(spec, 1)->first_fault_time(), kInf);
  spec.actuators = {{{{0.0, 4.0, "0.5", "0"}}}, {{{6.0, 7.0, "0.5", "0"}}}};  // ends at 4
  EXPECT_DOUBLE_EQ(CreateOrDie(spec, 2)->first_fault_time(), 4.0);
}

TEST(FaultModelTest, DisturbanceEvaluatesThePaperFormula) {
  FaultScenarioSpec spec;
  spec.disturbances = {"0.05*q1*dq1*sin(t)", "0.05*q2*dq2*sin(t)"};
  auto model = CreateOrDie(spec, 2);
  ASSERT_NE(model, nullptr);
  EXPECT_TRUE(model->has_disturbance());
  const Eigen::Vector2d q(0.3, -0.4), dq(1.2, 0.7);
  const double t = 2.2;
  Eigen::Vector2d d;
  model->Evaluate(t, q, dq, d);
  EXPECT_NEAR(d[0], 0.05 * 0.3 * 1.2 * std::sin(t), 1e-16);
  EXPECT_NEAR(d[1], 0.05 * -0.4 * 0.7 * std::sin(t), 1e-16);

  auto none = CreateOrDie(FaultScenarioSpec{}, 2);
  EXPECT_FALSE(none->has_disturbance());
  d.setConstant(9.0);
  none->Evaluate(t, q, dq, d);
  EXPECT_EQ(d, Eigen::Vector2d::Zero());
}

TEST(FaultModelTest, ApplyAndEvaluateDoNotAllocate) {
  FaultScenarioSpec spec = PaperMimoFaults(-1.0);
  spec.disturbances = {"0.05*q1*dq1*sin(t)", "0.05*q2*dq2*sin(t)"};
  spec.saturation_limits = {50.0};
  auto model = CreateOrDie(spec, 2);
  ASSERT_NE(model, nullptr);
  Eigen::VectorXd q = Eigen::Vector2d(0.1, 0.2), dq = Eigen::Vector2d(0.3, 0.4);
  Eigen::VectorXd u = Eigen::Vector2d(1.0, 2.0), ua(2), rho(2), d(2);
  bool ok = true;
  const long long before = alloc_count::g_new_calls.load();
  for (int i = 0; i < 60000; ++i) {  // crosses the jump at 3 s
    const double t = i * 1e-4;
    ok = !model->Apply(t, q, dq, u, ua, rho).has_value() && ok;
    model->Evaluate(t, q, dq, d);
  }
  const long long after = alloc_count::g_new_calls.load();
  EXPECT_TRUE(ok);
  EXPECT_EQ(after - before, 0);
  EXPECT_DOUBLE_EQ(rho[1], 0.2);
}


// SetStepTimes: ρ and ε of t alone evaluated a block of steps ahead give, bit for bit, what
// Apply() evaluates per call — across pieces that switch inside a block, an actuator whose ρ
// reads the state (per call), a healthy one, pieces with healthy gaps and a ternary (evaluated
// value by value inside the block), τ_d sharing sin(t) and cos(t) with them; at times off the
// steps, −0, and back to t = 0 as a second run does. And the loop allocates nothing.
TEST(FaultModelTest, ApplyAtStepTimesEvaluatesAheadBitForBit) {
  FaultScenarioSpec spec;
  spec.actuators.resize(4);
  spec.actuators[0].segments = {{0, 0.05, "1-0.2*tanh(t)", "0.01*tanh(2*t)"},
                                {0.05, kForever, "0.8+0.05*sin(t)", "0.01*cos(t)"}};
  spec.actuators[1].segments = {{0, kForever, "0.9+0.1*cos(t)*q1", "0.01*dq2"}};
  spec.actuators[3].segments = {{0.0123, 0.0456, "0.2+0.05*cos(t)", "1/(t-0.03)"},
                                {0.06, kForever, "t>0.07?0.5:0.9", "0"}};  // ?: runs per value
  spec.disturbances = {"0.02*dq1*sin(t)", "0.02*dq2*cos(t)", "0", "q4*cos(t)^2"};
  spec.saturation_limits = {30.0};
  auto ahead = CreateOrDie(spec, 4);
  auto per_call = CreateOrDie(spec, 4);
  ASSERT_NE(ahead, nullptr);
  ASSERT_NE(per_call, nullptr);
  const double dt = 3e-5;
  ahead->SetStepTimes(dt);
  // Bit for bit, without allocating (the loop below counts allocations).
  const auto same = [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    for (Eigen::Index i = 0; i < a.size(); ++i) {
      if (std::bit_cast<std::uint64_t>(a[i]) != std::bit_cast<std::uint64_t>(b[i])) return false;
    }
    return a.size() == b.size();
  };
  Eigen::VectorXd q(4), dq(4), u(4), ua(4), ua_ref(4), rho(4), rho_ref(4), d(4), d_ref(4);
  const auto compare = [&](double t, int k) {
    q << 0.1 * k, -0.2, 0.3, std::sin(0.01 * k);
    dq << 1.0, 0.001 * k, -0.5, 0.0;
    u << 10.0, -k * 0.01, 5.0, 40.0;
    const auto bad = ahead->Apply(t, q, dq, u, ua, rho);
    const auto bad_ref = per_call->Apply(t, q, dq, u, ua_ref, rho_ref);
    const bool ok = !bad.has_value(), ok_ref = !bad_ref.has_value();
    ASSERT_EQ(ok, ok_ref) << "t = " << t;
    if (!ok) {
      ASSERT_EQ(bad->name(), bad_ref->name()) << "t = " << t;
    } else {
      ASSERT_TRUE(same(ua, ua_ref)) << "t = " << t << ": " << ua.transpose() << " vs "
                                    << ua_ref.transpose();
      ASSERT_TRUE(same(rho, rho_ref)) << "t = " << t << ": " << rho.transpose() << " vs "
                                      << rho_ref.transpose();
    }
    ahead->Evaluate(t, q, dq, d);
    per_call->Evaluate(t, q, dq, d_ref);
    ASSERT_TRUE(same(d, d_ref)) << "t = " << t << ": " << d.transpose() << " vs "
                                << d_ref.transpose();
  };
  compare(0.0, 0);  // the first block is filled here (filling allocates nothing, but be sure)
  const long long before = alloc_count::g_new_calls.load();
  for (int k = 1; k < 3000; ++k) {  // 47 blocks; the switches at 0.0123, 0.03, 0.0456, 0.05 s
    compare(static_cast<double>(k) * dt, k);  // (ASSERT_NO_FATAL_FAILURE would allocate)
    if (HasFatalFailure()) return;
  }
  EXPECT_EQ(alloc_count::g_new_calls.load() - before, 0);
  // Off the steps, −0, and a second run from t = 0.
  for (const double t : {0.0123 + dt / 3, -0.0, 0.0301, 1e-300}) {
    ASSERT_NO_FATAL_FAILURE(compare(t, 7));
  }
  for (int k = 0; k < 200; ++k) ASSERT_NO_FATAL_FAILURE(compare(static_cast<double>(k) * dt, k));
}

// A piece's ρ over many times in bulk is PieceRho at each, bit for bit (the pre-run check's
// blocks against the per-tick path), for pieces of t and of the state.
TEST(FaultModelTest, PieceRhoAtTimesIsPieceRhoBitForBit) {
  FaultScenarioSpec spec;
  spec.actuators.resize(2);
  spec.actuators[0].segments = {{0, 5, "1-0.2*tanh(t)", "0"}, {5, kForever, "0.8+0.05*sin(t)", "0"}};
  spec.actuators[1].segments = {{0, kForever, "0.9+0.1*cos(t)*q1-dq2", "0"}};
  auto faults = FaultModel::Create(spec, 2);
  ASSERT_TRUE(faults.ok()) << faults.status();
  const Eigen::Vector2d q(0.5, 0.1), dq(0.0, -0.25);
  std::vector<double> times, bulk;
  for (int k = 0; k < 9000; ++k) times.push_back(static_cast<double>(k) * 1e-3);
  bulk.resize(times.size());
  const std::pair<int, int> pieces[] = {{0, 0}, {0, 1}, {1, 0}};
  for (const auto& [i, piece] : pieces) {
    (*faults)->PieceRhoAtTimes(i, piece, times, q, dq, bulk);
    for (std::size_t j = 0; j < times.size(); ++j) {
      const double one = (*faults)->PieceRho(i, piece, times[j], q, dq);
      ASSERT_EQ(std::bit_cast<std::uint64_t>(bulk[j]), std::bit_cast<std::uint64_t>(one))
          << "actuator " << i << " piece " << piece << " t = " << times[j];
    }
  }
  const std::vector<FaultModel::RhoPiece> listed = (*faults)->RhoPieces(1);
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_TRUE(listed[0].uses_time);
  EXPECT_TRUE(listed[0].uses_state);
  EXPECT_EQ(listed[0].rho, "0.9+0.1*cos(t)*q1-dq2");
  EXPECT_FALSE((*faults)->RhoPieces(0)[1].uses_state);
}

}  // namespace
}  // namespace armbench::scenes
