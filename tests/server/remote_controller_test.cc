#include "server/remote_controller.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <span>
#include <vector>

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

// A remote side that answers with `answers` in turn and records what it was shown.
struct Script {
  explicit Script(std::vector<std::vector<double>> a) : answers(std::move(a)) {}
  std::vector<std::vector<double>> answers;
  std::vector<std::int64_t> ticks;
  std::vector<double> times, q0;
  RemoteController::Exchange Exchange() {
    return [this](std::int64_t tick, const controllers::ControlInput& in)
               -> absl::StatusOr<std::span<const double>> {
      ticks.push_back(tick);
      times.push_back(in.t);
      q0.push_back(in.q[0]);
      const std::vector<double>& u = answers[ticks.size() - 1];
      return std::span<const double>(u);
    };
  }
};

TEST(RemoteController, TakesTheAnswerAsUAndShowsTheObservation) {
  Script script({{1.0, -2.0}, {3.0, 4.0}});
  RemoteController law(2, script.Exchange());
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

TEST(RemoteController, RefusesAnAnswerOfTheWrongSizeAndHoldsU) {
  Script script({{1.0, 2.0}, {5.0}, {7.0, 8.0}});
  RemoteController law(2, script.Exchange());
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
    RemoteController law(2, script.Exchange());
    Eigen::VectorXd u = Eigen::VectorXd::Zero(2);
    const std::span<double> s;
    law.compute(Measured().At(0.0), 1e-3, u, s);
    EXPECT_THAT(std::string(law.status().message()), HasSubstr("u[1]: must be finite, got "));
    EXPECT_EQ(u, Eigen::Vector2d::Zero());
  }
}

TEST(RemoteController, KeepsTheExchangesFailureAndResetClearsIt) {
  int calls = 0;
  RemoteController law(2, [&](std::int64_t, const controllers::ControlInput&)
                              -> absl::StatusOr<std::span<const double>> {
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

}  // namespace
}  // namespace armbench::server
