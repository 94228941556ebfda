#include "client/study_random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace armbench::client {
namespace {

// The first outputs of Vigna's reference splitmix64.c for seed 1234567 (also computed by an
// independent Python implementation with exact integers).
TEST(SplitMix64, FirstOutputsMatchTheReference) {
  SplitMix64 rng(1234567);
  const std::vector<std::uint64_t> expected = {6457827717110365317ULL, 3203168211198807973ULL,
                                               9817491932198370423ULL, 4593380528125082431ULL,
                                               16408922859458223821ULL};
  for (std::uint64_t e : expected) EXPECT_EQ(rng.Next(), e);
  SplitMix64 zero(0);
  EXPECT_EQ(zero.Next(), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(zero.Next(), 0x6e789e6aa1b965f4ULL);
}

// (x >> 11)·2⁻⁵³ of seed 42's outputs, and the transforms on them (expected values from Python).
TEST(SplitMix64, TransformsAreTheDocumentedFormulas) {
  SplitMix64 u(42);
  EXPECT_EQ(u.Uniform01(), 0.7415648787718233);
  EXPECT_EQ(u.Uniform01(), 0.1599103928769201);
  EXPECT_EQ(u.Uniform01(), 0.27860113025513866);
  SplitMix64 n(42);  // Box–Muller on the first two uniforms
  EXPECT_NEAR(n.Normal(0.0, 1.0), 0.8822489062222688, 1e-15);
  SplitMix64 l(42);
  l.Next();
  l.Next();
  EXPECT_NEAR(l.LogUniform(1.0, 1000.0), 6.851779696588102, 1e-12);
  SplitMix64 c(42);
  EXPECT_EQ(c.Index(4), 2u);  // floor(0.7416·4)
}

TEST(SplitMix64, MomentsOfTheDistributions) {
  SplitMix64 rng(7);
  const int n = 200000;
  double sum = 0, sum2 = 0, lsum = 0;
  std::vector<int> counts(5, 0);
  for (int i = 0; i < n; ++i) {
    const double z = rng.Normal(2.0, 3.0);
    sum += z;
    sum2 += (z - 2.0) * (z - 2.0);
    const double v = rng.LogUniform(0.1, 10.0);
    ASSERT_GE(v, 0.1);
    ASSERT_LT(v, 10.0);
    lsum += std::log10(v);
    ++counts[rng.Index(5)];
  }
  // 5 standard errors: the mean of N(2, 3²) (se 3/√n), log10 of log-uniform(0.1, 10) is uniform
  // on [-1, 1) (mean 0, se 0.577/√n).
  EXPECT_NEAR(sum / n, 2.0, 5 * 3.0 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2 / n), 3.0, 0.03);
  EXPECT_NEAR(lsum / n, 0.0, 5 * 0.577 / std::sqrt(n));
  for (int c : counts) EXPECT_NEAR(c, n / 5.0, 5 * std::sqrt(n * 0.2 * 0.8));
}

}  // namespace
}  // namespace armbench::client
