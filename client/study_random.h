#pragma once
// Portable random numbers for studies: SplitMix64 (Steele, Lea & Flood, "Fast splittable
// pseudorandom number generators", OOPSLA 2014; Vigna's reference splitmix64.c) and explicit
// transforms, so that a study draws the same points with every compiler and standard library
// (std:: distributions are implementation-defined).
//
//   next:        z = (state += 0x9e3779b97f4a7c15); z = (z ^ z>>30)·0xbf58476d1ce4e5b9;
//                z = (z ^ z>>27)·0x94d049bb133111eb; return z ^ z>>31
//   Uniform01:   (next >> 11)·2⁻⁵³ ∈ [0, 1), 53 random bits, exact in a double
//   Normal:      mean + std·√(−2 ln(1 − u1))·cos(2π·u2)   (Box–Muller; 1 − u1 ∈ (0, 1])
//   LogUniform:  exp(ln low + (ln high − ln low)·u)
//   Index(n):    floor(u·n), in [0, n)

#include <cstddef>
#include <cstdint>

namespace armbench::client {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}

  /// The next 64 random bits.
  std::uint64_t Next();
  /// Uniform on [0, 1).
  double Uniform01();
  /// Uniform on [low, high).
  double Uniform(double low, double high);
  /// Normal by Box–Muller (two draws, the cosine branch).
  double Normal(double mean, double std);
  /// Log-uniform on [low, high), low > 0.
  double LogUniform(double low, double high);
  /// An index uniform in [0, n), n ≥ 1.
  std::size_t Index(std::size_t n);

 private:
  std::uint64_t state_;
};

}  // namespace armbench::client
