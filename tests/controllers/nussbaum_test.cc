#include "controllers/nussbaum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

namespace armbench::controllers::nussbaum_test {
namespace {

constexpr double kPi = std::numbers::pi;

NussbaumParams Kind(NussbaumKind kind) {
  NussbaumParams p;
  p.kind = kind;
  return p;
}

TEST(NussbaumTest, ExpSqCosMatchesPaperFormula) {
  const NussbaumParams p;  // paper: exp(0.07ζ²)·cos(0.1πζ)
  for (double z : {0.0, 1.0, 2.5, 7.3, 12.0, 21.7}) {
    const double expected = std::exp(0.07 * z * z) * std::cos(0.1 * kPi * z);
    EXPECT_NEAR(NussbaumGain(p, z), expected, 1e-12 * std::max(1.0, std::abs(expected))) << z;
  }
  EXPECT_DOUBLE_EQ(NussbaumGain(p, 0.0), 1.0);
}

TEST(NussbaumTest, ExpSqCosUsesItsAAndBParameters) {
  NussbaumParams p;
  p.a = 0.2;
  p.b = 0.5;
  const double z = 1.3;
  EXPECT_NEAR(NussbaumGain(p, z), std::exp(0.2 * z * z) * std::cos(0.5 * kPi * z), 1e-12);
}

TEST(NussbaumTest, OtherKindsMatchTheirFormulas) {
  for (double z : {0.0, 0.4, 2.0, 4.5, 9.0}) {
    EXPECT_NEAR(NussbaumGain(Kind(NussbaumKind::kZeta2Sin), z), z * z * std::sin(z), 1e-12);
    EXPECT_NEAR(NussbaumGain(Kind(NussbaumKind::kExpSin), z), std::exp(z) * std::sin(z),
                1e-12 * std::exp(z));
    EXPECT_NEAR(NussbaumGain(Kind(NussbaumKind::kExpSqSin), z), std::exp(z * z) * std::sin(z),
                1e-12 * std::exp(z * z));
  }
}

TEST(NussbaumTest, ExpSqCosHasTheSignOfCosAndCrossesZeroAtFiveFifteenTwentyFive) {
  const NussbaumParams p;
  for (double z = 0.0; z <= 40.0; z += 0.01) {
    const double c = std::cos(0.1 * kPi * z);
    if (std::abs(c) < 1e-9) continue;
    EXPECT_EQ(std::signbit(NussbaumGain(p, z)), std::signbit(c)) << z;
  }
  const double d = 1e-3;
  EXPECT_GT(NussbaumGain(p, 5.0 - d), 0.0);
  EXPECT_LT(NussbaumGain(p, 5.0 + d), 0.0);
  EXPECT_LT(NussbaumGain(p, 15.0 - d), 0.0);
  EXPECT_GT(NussbaumGain(p, 15.0 + d), 0.0);
  EXPECT_GT(NussbaumGain(p, 25.0 - d), 0.0);
  EXPECT_LT(NussbaumGain(p, 25.0 + d), 0.0);
  EXPECT_NEAR(NussbaumGain(p, 5.0), 0.0, 1e-12);
}

TEST(NussbaumTest, SineKindsCrossZeroAtMultiplesOfPi) {
  const double d = 1e-3;
  for (NussbaumKind kind :
       {NussbaumKind::kZeta2Sin, NussbaumKind::kExpSin, NussbaumKind::kExpSqSin}) {
    const NussbaumParams p = Kind(kind);
    EXPECT_GT(NussbaumGain(p, 1.0), 0.0) << NussbaumName(kind);
    EXPECT_GT(NussbaumGain(p, kPi - d), 0.0) << NussbaumName(kind);
    EXPECT_LT(NussbaumGain(p, kPi + d), 0.0) << NussbaumName(kind);
    EXPECT_LT(NussbaumGain(p, 2 * kPi - d), 0.0) << NussbaumName(kind);
    EXPECT_GT(NussbaumGain(p, 2 * kPi + d), 0.0) << NussbaumName(kind);
  }
}

// Nussbaum property: (1/ζ)∫₀^ζ ħ takes arbitrarily large values of both signs. Checked on a
// finite range (chosen per kind so that ħ stays finite): the running mean exceeds +L and −L.
TEST(NussbaumTest, EveryKindHasRunningMeanOfBothSignsBeyondTen) {
  struct Case {
    NussbaumKind kind;
    double zeta_max;
  };
  const double kL = 10.0;
  for (const Case& c : {Case{NussbaumKind::kExpSqCos, 40.0}, Case{NussbaumKind::kZeta2Sin, 60.0},
                        Case{NussbaumKind::kExpSin, 20.0}, Case{NussbaumKind::kExpSqSin, 8.0}}) {
    const NussbaumParams p = Kind(c.kind);
    const double dz = 1e-4;
    double integral = 0.0, max_mean = -std::numeric_limits<double>::infinity(),
           min_mean = std::numeric_limits<double>::infinity();
    double prev = NussbaumGain(p, 0.0);
    for (double z = dz; z <= c.zeta_max; z += dz) {
      const double cur = NussbaumGain(p, z);
      integral += 0.5 * (prev + cur) * dz;  // trapezoid
      prev = cur;
      max_mean = std::max(max_mean, integral / z);
      min_mean = std::min(min_mean, integral / z);
    }
    EXPECT_GT(max_mean, kL) << NussbaumName(c.kind);
    EXPECT_LT(min_mean, -kL) << NussbaumName(c.kind);
  }
}

TEST(NussbaumTest, OverflowsToInfinityRatherThanSaturating) {
  EXPECT_TRUE(std::isinf(NussbaumGain(Kind(NussbaumKind::kExpSqSin), 30.0)));
  EXPECT_FALSE(std::isfinite(NussbaumGain(NussbaumParams{}, 200.0)));
}

TEST(NussbaumTest, NamesRoundTripAndUnknownNameListsKnownOnes) {
  for (NussbaumKind kind : {NussbaumKind::kExpSqCos, NussbaumKind::kZeta2Sin, NussbaumKind::kExpSin,
                            NussbaumKind::kExpSqSin}) {
    auto parsed = ParseNussbaumKind(NussbaumName(kind));
    ASSERT_TRUE(parsed.ok()) << NussbaumName(kind);
    EXPECT_EQ(*parsed, kind);
  }
  EXPECT_EQ(NussbaumName(NussbaumKind::kExpSqCos), "exp_sq_cos");
  EXPECT_EQ(NussbaumName(NussbaumKind::kZeta2Sin), "zeta2_sin");
  EXPECT_EQ(NussbaumName(NussbaumKind::kExpSin), "exp_sin");
  EXPECT_EQ(NussbaumName(NussbaumKind::kExpSqSin), "exp_sq_sin");
  auto bad = ParseNussbaumKind("cos");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.status().message(),
            "unknown Nussbaum function \"cos\"; known: exp_sq_cos, zeta2_sin, exp_sin, exp_sq_sin");
}

TEST(NuTest, KindsMatchTheirFormulas) {
  const NuParams exp_nu{NuKind::kExp, 0.5, 0.5};
  const NuParams constant{NuKind::kConstant, 0.5, 0.5};
  const NuParams inverse{NuKind::kInverseSquare, 0.5, 0.5};
  for (double t : {0.0, 0.3, 2.0, 10.0}) {
    EXPECT_NEAR(Nu(exp_nu, t), 0.5 * std::exp(-0.5 * t), 1e-15) << t;
    EXPECT_EQ(Nu(constant, t), 0.5) << t;
    EXPECT_NEAR(Nu(inverse, t), 0.5 / ((1.0 + t) * (1.0 + t)), 1e-15) << t;
  }
  EXPECT_DOUBLE_EQ(Nu(NuParams{NuKind::kExp, 2.0, 3.0}, 1.0), 2.0 * std::exp(-3.0));
}

// ν ≥ 0, decreasing, and ∫₀^T ν matches the closed form ν0/c·(1 − e^{−cT}) resp.
// ν0·(1 − 1/(1+T)), bounded by ν0/c resp. ν0; the constant ν grows as ν0·T (not integrable).
// Midpoint rule: it under-estimates the integral of a convex ν, so the bounds are strict.
TEST(NuTest, ExpAndInverseSquareDecreaseAndAreIntegrableConstantIsNot) {
  const NuParams exp_nu{NuKind::kExp, 0.5, 0.5};
  const NuParams inverse{NuKind::kInverseSquare, 0.5, 0.5};
  const NuParams constant{NuKind::kConstant, 0.5, 0.5};
  const double dt = 1e-3, T = 200.0;
  double i_exp = 0.0, i_inv = 0.0, i_const = 0.0;
  for (double t = 0.0; t < T - dt / 2; t += dt) {
    EXPECT_LT(Nu(exp_nu, t + dt), Nu(exp_nu, t));
    EXPECT_LT(Nu(inverse, t + dt), Nu(inverse, t));
    EXPECT_GE(Nu(exp_nu, t + dt), 0.0);
    i_exp += Nu(exp_nu, t + dt / 2) * dt;
    i_inv += Nu(inverse, t + dt / 2) * dt;
    i_const += Nu(constant, t + dt / 2) * dt;
  }
  EXPECT_NEAR(i_exp, 0.5 / 0.5 * (1.0 - std::exp(-0.5 * T)), 1e-6);
  EXPECT_NEAR(i_inv, 0.5 * (1.0 - 1.0 / (1.0 + T)), 1e-6);
  EXPECT_LE(i_exp, 1.0);
  EXPECT_LE(i_inv, 0.5);
  EXPECT_NEAR(i_const, 0.5 * T, 1e-6);
}

TEST(NuTest, NamesRoundTripAndUnknownNameListsKnownOnes) {
  for (NuKind kind : {NuKind::kExp, NuKind::kConstant, NuKind::kInverseSquare}) {
    auto parsed = ParseNuKind(NuName(kind));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, kind);
  }
  EXPECT_EQ(NuName(NuKind::kExp), "exp");
  EXPECT_EQ(NuName(NuKind::kConstant), "constant");
  EXPECT_EQ(NuName(NuKind::kInverseSquare), "inverse_square");
  auto bad = ParseNuKind("linear");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(),
            "unknown nu function \"linear\"; known: exp, constant, inverse_square");
}

TEST(NussbaumValidateTest, RefusesNonPositiveOrNonFiniteParametersNamingTheField) {
  const base::FieldPath path = base::FieldPath().Field("nussbaum");
  EXPECT_TRUE(Validate(NussbaumParams{}, path).ok());
  NussbaumParams p;
  p.a = -1.0;
  EXPECT_EQ(Validate(p, path).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Validate(p, path).message(), "nussbaum.a: must be > 0, got -1");
  p = NussbaumParams{};
  p.b = 0.0;
  EXPECT_EQ(Validate(p, path).message(), "nussbaum.b: must be > 0, got 0");
  p.b = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(Validate(p, path).message(), "nussbaum.b: must be finite, got nan");
  p.b = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Validate(p, path).message(), "nussbaum.b: must be finite, got inf");
}

TEST(NuValidateTest, RefusesNonPositiveOrNonFiniteParametersNamingTheField) {
  const base::FieldPath path = base::FieldPath().Field("controller").Field("pd").Field("nu");
  EXPECT_TRUE(Validate(NuParams{}, path).ok());
  NuParams p;
  p.nu0 = -1.0;
  EXPECT_EQ(Validate(p, path).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Validate(p, path).message(), "controller.pd.nu.nu0: must be > 0, got -1");
  p = NuParams{};
  p.c = -1.0;
  EXPECT_EQ(Validate(p, path).message(), "controller.pd.nu.c: must be > 0, got -1");
  p.c = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Validate(p, path).message(), "controller.pd.nu.c: must be finite, got inf");
}

}  // namespace
}  // namespace armbench::controllers::nussbaum_test
