#pragma once
// Portable random numbers: SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number
// generators", OOPSLA 2014; Vigna's reference splitmix64.c) and explicit transforms, so that a
// study's points and a sensor's noise are the same draws with every compiler and standard
// library (std:: distributions are implementation-defined).
//
//   next:        z = (state += 0x9e3779b97f4a7c15); z = (z ^ z>>30)·0xbf58476d1ce4e5b9;
//                z = (z ^ z>>27)·0x94d049bb133111eb; return z ^ z>>31
//   Uniform01:   (next >> 11)·2⁻⁵³ ∈ [0, 1), 53 random bits, exact in a double
//   Normal:      mean + std·√(−2 ln(1 − u1))·cos(2π·u2)   (Box–Muller; 1 − u1 ∈ (0, 1])
//   LogUniform:  exp(ln low + (ln high − ln low)·u)
//   Index(n):    floor(u·n), in [0, n)

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>

namespace armbench::base {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}

  /// The next 64 random bits.
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// Uniform on [0, 1).
  double Uniform01() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  /// Uniform on [low, high).
  double Uniform(double low, double high) { return low + (high - low) * Uniform01(); }
  /// Normal by Box–Muller (two draws, the cosine branch).
  double Normal(double mean, double std) {
    const double u1 = Uniform01();
    const double u2 = Uniform01();
    return mean +
           std * std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  /// Log-uniform on [low, high), low > 0.
  double LogUniform(double low, double high) {
    const double a = std::log(low);
    return std::exp(a + (std::log(high) - a) * Uniform01());
  }
  /// An index uniform in [0, n), n ≥ 1.
  std::size_t Index(std::size_t n) {
    const auto i = static_cast<std::size_t>(Uniform01() * static_cast<double>(n));
    return i < n ? i : n - 1;  // (u·n rounds to n only for n beyond 2^53)
  }

 private:
  std::uint64_t state_;
};

}  // namespace armbench::base
