#pragma once
// The loop's step times k·dt (as it computes them: static_cast<double>(k)·dt) in blocks of
// kRows consecutive steps, for what is evaluated ahead of the loop because it depends on t
// alone: the fault profiles of t, the parts of t of τ_d, the reference. The loop asks for the
// row of its time; a time outside the current block refills it, a time that is not a step time
// (bit for bit) has no row and is evaluated per call.

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <span>

#include "scenes/expression.h"

namespace armbench::scenes {

class StepBlocks {
 public:
  static constexpr int kRows = ExpressionContext::kBlockValues;

  /// Step times k·dt from now on; dt ≤ 0 (or not finite) turns the blocks off: no time has a row.
  void Reset(double dt) {
    dt_ = dt > 0.0 && std::isfinite(dt) ? dt : 0.0;
    first_ = -1;
    next_row_ = 0;
  }
  bool on() const { return dt_ > 0.0; }

  /// The row of t in the current block, −1 when t is not a step time. When t is a step time
  /// outside the block, the block becomes the kRows steps from t's and `fill(times)` is called
  /// with their times before the row is returned.
  template <class Fill>
  int Row(double t, Fill&& fill) {
    const auto bits = std::bit_cast<std::uint64_t>(t);
    // The loop's next step first (bit for bit: −0 is not the step time +0).
    if (first_ >= 0 && next_row_ < kRows &&
        std::bit_cast<std::uint64_t>(times_[static_cast<std::size_t>(next_row_)]) == bits) {
      return next_row_++;
    }
    if (!on()) return -1;
    const double steps = std::nearbyint(t / dt_);
    if (!(steps >= 0.0 && steps < 0x1p53)) return -1;
    const auto k = static_cast<std::int64_t>(steps);
    if (std::bit_cast<std::uint64_t>(static_cast<double>(k) * dt_) != bits) return -1;
    if (first_ < 0 || k < first_ || k >= first_ + kRows) {
      first_ = k;
      for (int i = 0; i < kRows; ++i) {
        times_[static_cast<std::size_t>(i)] = static_cast<double>(k + i) * dt_;
      }
      fill(std::span<const double>(times_));
    }
    const auto row = static_cast<int>(k - first_);
    next_row_ = row + 1;
    return row;
  }

  /// The row the last Row() returned when t is its time, else −1 (a second reader of the same
  /// step: τ_d after ρ and ε).
  int LastRow(double t) const {
    if (first_ < 0 || next_row_ < 1) return -1;
    const auto row = static_cast<std::size_t>(next_row_ - 1);
    return std::bit_cast<std::uint64_t>(times_[row]) == std::bit_cast<std::uint64_t>(t)
               ? next_row_ - 1
               : -1;
  }

 private:
  double dt_{0.0};
  std::int64_t first_{-1};  // the block's first step, −1: none yet
  int next_row_{0};         // the row the loop's next step reads
  std::array<double, kRows> times_{};
};

}  // namespace armbench::scenes
