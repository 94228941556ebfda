#include "server/remote_controller.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <span>
#include <vector>

#include "absl/strings/str_cat.h"

namespace armbench::server {
namespace {

using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A fixed measured state of two joints.
struct Measured {
  Eigen::VectorXd q{Eigen::VectorXd::Constant(2, 0.1)}, dq{Eigen::VectorXd::Constant(2, 0.2)},
      q_ref{Eigen::VectorXd::Constant(2, 0.3)}, dq_ref{Eigen::VectorXd::Constant(2, 0.4)},
      ddq_ref{Eigen::VectorXd::Constant(2, 0.5)};
  controllers::ControlInput At(double t) const { return {t, q, dq, q_ref, dq_ref, ddq_ref}; }
};

// A remote side that answers with `answers` (and `states`, when given) in turn and records what
// it was shown.
struct Script {
  explicit Script(std::vector<std::vector<double>> a, std::vector<std::vector<double>> s = {})
      : answers(std::move(a)), states(std::move(s)) {}
  std::vector<std::vector<double>> answers, states;
  std::vector<std::int64_t> ticks;
  std::vector<double> times, q0;
  RemoteController::Exchange Exchange() {
    return [this](std::int64_t tick, const controllers::ControlInput& in)
               -> absl::StatusOr<RemoteController::Answer> {
      ticks.push_back(tick);
      times.push_back(in.t);
      q0.push_back(in.q[0]);
      const std::size_t k = ticks.size() - 1;
      return RemoteController::Answer{
          .u = answers[k], .states = states.empty() ? std::span<const double>() : states[k]};
    };
  }
};

using Declared = std::vector<RemoteController::DeclaredState>;

RemoteController::DeclaredState Declare(const std::string& name, controllers::Width width,
                                        controllers::StateKind kind) {
  return {.name = name, .doc = "", .width = width, .unit = {}, .kind = kind};
}

TEST(RemoteController, TakesTheAnswerAsUAndShowsTheObservation) {
  Script script({{1.0, -2.0}, {3.0, 4.0}});
  RemoteController law(2, {}, script.Exchange());
  const Measured x;
  Eigen::VectorXd u(2);
  EXPECT_TRUE(law.states().empty());  // no signals of its own: no s, no ζ
  const std::span<double> s;
  law.compute(x.At(0.0), 1e-3, u, s);
  EXPECT_EQ(u, Eigen::Vector2d(1.0, -2.0));
  law.compute(x.At(1e-3), 1e-3, u, s);
  EXPECT_EQ(u, Eigen::Vector2d(3.0, 4.0));
  EXPECT_EQ(script.ticks, (std::vector<std::int64_t>{0, 1}));
  EXPECT_EQ(script.times, (std::vector<double>{0.0, 1e-3}));
  EXPECT_EQ(script.q0, (std::vector<double>{0.1, 0.1}));
  EXPECT_TRUE(law.status().ok());
  EXPECT_EQ(law.ticks(), 2);
}

// The batched lockstep: an answer held for 2 more ticks answers them without an exchange, its
// u and states taken as they came; the tick after asks again, with its own tick index.
TEST(RemoteController, AHeldAnswerAnswersTheNextTicksWithoutAnExchange) {
  std::vector<std::int64_t> asked;
  const std::vector<double> first_u = {1.0, -2.0}, first_states = {0.5};
  const std::vector<double> next_u = {3.0, 4.0}, next_states = {0.25};
  RemoteController law(
      2, {Declare("zeta", controllers::Width::kScalar, controllers::StateKind::kAdaptive)},
      [&](std::int64_t tick, const controllers::ControlInput&)
          -> absl::StatusOr<RemoteController::Answer> {
        asked.push_back(tick);
        if (tick == 0) return RemoteController::Answer{first_u, first_states, 2};
        return RemoteController::Answer{next_u, next_states, 0};
      });
  const Measured x;
  Eigen::VectorXd u(2);
  std::vector<double> states(1);
  std::vector<Eigen::VectorXd> us;
  std::vector<double> zetas;
  for (int k = 0; k < 4; ++k) {
    u.setConstant(kNaN);  // what the law leaves unwritten would show
    states[0] = kNaN;
    law.compute(x.At(k * 1e-3), 1e-3, u, states);
    us.push_back(u);
    zetas.push_back(states[0]);
  }
  EXPECT_EQ(asked, (std::vector<std::int64_t>{0, 3}));
  EXPECT_EQ(us[0], Eigen::Vector2d(1.0, -2.0));
  EXPECT_EQ(us[1], Eigen::Vector2d(1.0, -2.0));
  EXPECT_EQ(us[2], Eigen::Vector2d(1.0, -2.0));
  EXPECT_EQ(us[3], Eigen::Vector2d(3.0, 4.0));
  EXPECT_EQ(zetas, (std::vector<double>{0.5, 0.5, 0.5, 0.25}));
  EXPECT_EQ(law.ticks(), 4);
  // reset() forgets a hold in progress.
  asked.clear();
  law.compute(x.At(0.0), 1e-3, u, states);  // tick 4: holds for 0
  law.reset();
  law.compute(x.At(0.0), 1e-3, u, states);
  EXPECT_EQ(asked, (std::vector<std::int64_t>{4, 0}));
}

TEST(RemoteController, RefusesAnAnswerOfTheWrongSizeAndHoldsU) {
  Script script({{1.0, 2.0}, {5.0}, {7.0, 8.0}});
  RemoteController law(2, {}, script.Exchange());
  const Measured x;
  Eigen::VectorXd u(2);
  const std::span<double> s;
  law.compute(x.At(0.0), 1e-3, u, s);
  law.compute(x.At(1e-3), 1e-3, u, s);
  EXPECT_TRUE(absl::IsInvalidArgument(law.status()));
  EXPECT_THAT(std::string(law.status().message()),
              HasSubstr("u: must have 2 values (one per joint), got 1 (tick 1"));
  EXPECT_EQ(u, Eigen::Vector2d(1.0, 2.0));  // the last accepted u is held
  law.compute(x.At(2e-3), 1e-3, u, s);    // no further exchange once failed
  EXPECT_EQ(script.ticks.size(), 2u);
  EXPECT_EQ(u, Eigen::Vector2d(1.0, 2.0));
}

TEST(RemoteController, RefusesANonFiniteEntryNamingItsIndex) {
  for (const double bad : {kNaN, std::numeric_limits<double>::infinity()}) {
    Script script({{0.0, bad}});
    RemoteController law(2, {}, script.Exchange());
    Eigen::VectorXd u = Eigen::VectorXd::Zero(2);
    const std::span<double> s;
    law.compute(Measured().At(0.0), 1e-3, u, s);
    EXPECT_THAT(std::string(law.status().message()), HasSubstr("u[1]: must be finite, got "));
    EXPECT_EQ(u, Eigen::Vector2d::Zero());
  }
}

TEST(RemoteController, KeepsTheExchangesFailureAndResetClearsIt) {
  int calls = 0;
  RemoteController law(2, {}, [&](std::int64_t, const controllers::ControlInput&)
                                  -> absl::StatusOr<RemoteController::Answer> {
    ++calls;
    return absl::DeadlineExceededError("no answer within 1 s");
  });
  Eigen::VectorXd u = Eigen::VectorXd::Zero(2);
  const std::span<double> s;
  law.compute(Measured().At(0.0), 1e-3, u, s);
  law.compute(Measured().At(1e-3), 1e-3, u, s);
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(law.failed());
  EXPECT_EQ(law.status().message(), "no answer within 1 s");
  law.reset();
  EXPECT_FALSE(law.failed());
  EXPECT_EQ(law.ticks(), 0);
}

TEST(RemoteController, DeclaresTheClientsStatesAndRecordsTheirValues) {
  using controllers::StateKind;
  using controllers::Width;
  Script script({{1.0, 2.0}, {3.0, 4.0}}, {{0.5, 10.0, 20.0}, {0.75, 30.0, 40.0}});
  RemoteController law(2,
                       {Declare("zeta", Width::kScalar, StateKind::kAdaptive),
                        Declare("s", Width::kPerJoint, StateKind::kDerived)},
                       script.Exchange());
  ASSERT_EQ(law.states().size(), 2u);
  EXPECT_EQ(law.states()[0].name, "zeta");
  EXPECT_EQ(law.states()[0].kind, StateKind::kAdaptive);
  EXPECT_EQ(law.states()[1].name, "s");
  EXPECT_EQ(law.states()[1].width, Width::kPerJoint);
  EXPECT_EQ(controllers::StatesWidth(law.states(), 2), 3);
  Eigen::VectorXd u(2);
  std::vector<double> values(3, 0.0);
  law.compute(Measured().At(0.0), 1e-3, u, values);
  EXPECT_EQ(values, (std::vector<double>{0.5, 10.0, 20.0}));
  law.compute(Measured().At(1e-3), 1e-3, u, values);
  EXPECT_EQ(values, (std::vector<double>{0.75, 30.0, 40.0}));
  EXPECT_TRUE(law.status().ok());
}

TEST(RemoteController, RefusesAnAnswerWithTheWrongNumberOfStates) {
  Script script({{1.0, 2.0}}, {{0.5, 1.0}});
  RemoteController law(
      2, {Declare("s", controllers::Width::kPerJoint, controllers::StateKind::kDerived),
          Declare("zeta", controllers::Width::kScalar, controllers::StateKind::kAdaptive)},
      script.Exchange());
  Eigen::VectorXd u = Eigen::VectorXd::Zero(2);
  std::vector<double> values(3, 0.0);
  law.compute(Measured().At(0.0), 1e-3, u, values);
  EXPECT_TRUE(absl::IsInvalidArgument(law.status()));
  EXPECT_THAT(std::string(law.status().message()),
              HasSubstr("states: must have 3 values (the declared states', per-joint ones m = 2 "
                        "each), got 2 (tick 0"));
  EXPECT_EQ(u, Eigen::Vector2d::Zero());
}

TEST(RemoteController, RefusesDeclarationsThatCannotBeRecordedNamingTheField) {
  using controllers::StateKind;
  using controllers::Width;
  const auto message = [](const Declared& states) {
    return std::string(RemoteController::CheckDeclarations(states).message());
  };
  EXPECT_TRUE(RemoteController::CheckDeclarations(
                  Declared{Declare("zeta", Width::kScalar, StateKind::kAdaptive),
                           Declare("s", Width::kPerJoint, StateKind::kDerived)})
                  .ok());
  EXPECT_THAT(message({Declare("Zeta", Width::kScalar, StateKind::kDerived)}),
              HasSubstr("states[0].name: must be lower snake case"));
  EXPECT_THAT(message({Declare("", Width::kScalar, StateKind::kDerived)}),
              HasSubstr("states[0].name: must be lower snake case"));
  EXPECT_THAT(message({Declare(std::string(33, 'a'), Width::kScalar, StateKind::kDerived)}),
              HasSubstr("at most 32 characters"));
  EXPECT_THAT(message({Declare("zeta", Width::kScalar, StateKind::kDerived),
                       Declare("u_a", Width::kPerJoint, StateKind::kDerived)}),
              HasSubstr("states[1].name: 'u_a' is a signal of the loop"));
  EXPECT_THAT(message({Declare("controllability_lambda_min", Width::kScalar,
                               StateKind::kDerived)}),
              HasSubstr("is a signal of the loop"));
  EXPECT_THAT(message({Declare("zeta", Width::kScalar, StateKind::kDerived),
                       Declare("zeta", Width::kScalar, StateKind::kAdaptive)}),
              HasSubstr("states[1].name: 'zeta' is declared twice (states[0] too)"));
  // An adaptive "abs_u" would report max_abs_u, a metric of the loop's table; a derived one
  // reports none.
  EXPECT_THAT(message({Declare("abs_u", Width::kScalar, StateKind::kAdaptive)}),
              HasSubstr("states[0].name: 'abs_u': its metrics max_abs_u or final_abs_u are the "
                        "loop's"));
  EXPECT_TRUE(RemoteController::CheckDeclarations(
                  Declared{Declare("abs_u", Width::kScalar, StateKind::kDerived)})
                  .ok());
  Declared many;
  for (int i = 0; i <= RemoteController::kMaxStates; ++i) {
    many.push_back(Declare(absl::StrCat("x", i), Width::kScalar, StateKind::kDerived));
  }
  EXPECT_THAT(message(many), HasSubstr("states: at most 16 states, got 17"));
}

}  // namespace
}  // namespace armbench::server
