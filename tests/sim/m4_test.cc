#include "sim/m4.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>

namespace armbench::sim {
namespace {

constexpr double kGap = std::numeric_limits<double>::quiet_NaN();

std::vector<double> Times(std::size_t n, double dt) {
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = static_cast<double>(i) * dt;
  return t;
}

bool Kept(const std::vector<std::size_t>& rows, std::size_t row) {
  return std::binary_search(rows.begin(), rows.end(), row);
}

TEST(M4Test, ColumnsSplitTheRangeEvenlyAndTheEndBelongsToTheLast) {
  const PixelColumns area{0, 1, 10};
  EXPECT_EQ(ColumnOf(0.0, area), 0);
  EXPECT_EQ(ColumnOf(0.0999, area), 0);
  EXPECT_EQ(ColumnOf(0.1, area), 1);
  EXPECT_EQ(ColumnOf(1.0, area), 9);
  EXPECT_EQ(ColumnOf(-0.01, area), -1);
  EXPECT_EQ(ColumnOf(1.01, area), 10);
}

TEST(M4Test, ASpikeBetweenSamplesOfAColumnIsKept) {
  // 1000 samples over 10 columns; one sample of 100 in the middle of column 3, another of -50 in
  // column 7: neither is a column's first or last.
  const std::vector<double> t = Times(1000, 0.001);
  std::vector<double> v(1000, 0.0);
  v[351] = 100;
  v[777] = -50;
  const std::vector<std::size_t> rows = M4Rows(t, v, {0, 1, 10});
  EXPECT_TRUE(Kept(rows, 351));
  EXPECT_TRUE(Kept(rows, 777));
  EXPECT_LE(rows.size(), 40u);
}

TEST(M4Test, EveryColumnKeepsItsFirstAndLastSample) {
  const std::vector<double> t = Times(1000, 0.001);
  std::vector<double> v(1000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::sin(0.05 * static_cast<double>(i));
  const PixelColumns area{0, 0.999, 10};
  const std::vector<std::size_t> rows = M4Rows(t, v, area);
  for (int c = 0; c < 10; ++c) {
    std::size_t first = v.size(), last = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (ColumnOf(t[i], area) != c) continue;
      first = std::min(first, i);
      last = std::max(last, i);
    }
    EXPECT_TRUE(Kept(rows, first)) << "column " << c;
    EXPECT_TRUE(Kept(rows, last)) << "column " << c;
  }
  // A monotone stretch keeps 2 per column (its first and last are its extremes), at most 4.
  EXPECT_LE(rows.size(), 40u);
  EXPECT_TRUE(std::is_sorted(rows.begin(), rows.end()));
  EXPECT_EQ(std::adjacent_find(rows.begin(), rows.end()), rows.end());
}

// The defining property, checked against a direct computation: per column, the kept rows have
// the same first, last, minimum and maximum values as all rows.
TEST(M4Test, KeptRowsHaveEachColumnsExtremesOnRandomSeries) {
  std::mt19937 rng(25);
  std::normal_distribution<double> noise(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const std::size_t n = 5000;
    std::vector<double> t = Times(n, 1e-3), v(n);
    double walk = 0;
    for (double& x : v) x = walk += noise(rng) * (trial % 2 ? 1.0 : 1e-6);
    const PixelColumns area{0.5, 4.0, 37 + trial};
    const std::vector<std::size_t> rows = M4Rows(t, v, area);
    struct Stats {
      double first, last, lo, hi;
    };
    const auto stats = [&](const auto& indices) {
      std::map<int, Stats> by_column;
      for (std::size_t i : indices) {
        const int c = ColumnOf(t[i], area);
        auto [it, fresh] = by_column.try_emplace(c, Stats{v[i], v[i], v[i], v[i]});
        it->second.last = v[i];
        it->second.lo = std::min(it->second.lo, v[i]);
        it->second.hi = std::max(it->second.hi, v[i]);
      }
      return by_column;
    };
    std::vector<std::size_t> all(n);
    for (std::size_t i = 0; i < n; ++i) all[i] = i;
    const auto full = stats(all), reduced = stats(rows);
    ASSERT_EQ(full.size(), reduced.size());
    for (const auto& [c, s] : full) {
      const Stats& r = reduced.at(c);
      EXPECT_EQ(r.first, s.first) << "column " << c;
      EXPECT_EQ(r.last, s.last) << "column " << c;
      EXPECT_EQ(r.lo, s.lo) << "column " << c;
      EXPECT_EQ(r.hi, s.hi) << "column " << c;
    }
    EXPECT_LE(rows.size(), 4u * (area.columns + 2));
  }
}

TEST(M4Test, AGapStaysAGapWithTheSamplesThatBoundIt) {
  const std::vector<double> t = Times(100, 0.01);
  std::vector<double> v(100, 1.0);
  for (std::size_t i = 40; i < 60; ++i) v[i] = kGap;
  v[20] = 5;
  const std::vector<std::size_t> rows = M4Rows(t, v, {0, 1, 1});
  // One column, two runs of finite values: each keeps its own first, last and extremes, and the
  // gap's first row breaks the line between them.
  EXPECT_EQ(rows, (std::vector<std::size_t>{0, 20, 39, 40, 60, 99}));
}

TEST(M4Test, SamplesOutsideTheAreaKeepTheLinesEnteringAndLeavingIt) {
  const std::vector<double> t = Times(1000, 0.01);  // 0 … 9.99
  std::vector<double> v(1000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<double>(i % 7);
  const std::vector<std::size_t> rows = M4Rows(t, v, {4.0, 6.0, 20});
  EXPECT_TRUE(Kept(rows, 399));  // the last sample before t0
  EXPECT_TRUE(Kept(rows, 601));  // the first after t1
  EXPECT_LE(rows.size(), 4u * 22);
}

TEST(M4Test, ABandKeepsItsLowestAndHighestEdgeAndItsEnds) {
  const std::vector<double> t = Times(10, 0.1);
  const std::vector<double> low = {0, -1, 0, 0, -3, 0, 0, 0, 0, 0};
  const std::vector<double> high = {1, 1, 1, 5, 1, 1, 1, 1, 2, 1};
  // One column: rows 0 and 9, the lowest low (4), the highest high (3); not row 1's -1 nor 8's 2.
  EXPECT_EQ(M4BandRows(t, low, high, {0, 1, 1}), (std::vector<std::size_t>{0, 3, 4, 9}));
  std::vector<double> gap = high;
  gap[6] = kGap;
  EXPECT_EQ(M4BandRows(t, low, gap, {0, 1, 1}), (std::vector<std::size_t>{0, 3, 4, 5, 6, 7, 8, 9}));
}

}  // namespace
}  // namespace armbench::sim
