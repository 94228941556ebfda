#include "client/study_random.h"

#include <cmath>
#include <numbers>

namespace armbench::client {

std::uint64_t SplitMix64::Next() {
  std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double SplitMix64::Uniform01() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

double SplitMix64::Uniform(double low, double high) { return low + (high - low) * Uniform01(); }

double SplitMix64::Normal(double mean, double std) {
  const double u1 = Uniform01();
  const double u2 = Uniform01();
  return mean + std * std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

double SplitMix64::LogUniform(double low, double high) {
  const double a = std::log(low);
  return std::exp(a + (std::log(high) - a) * Uniform01());
}

std::size_t SplitMix64::Index(std::size_t n) {
  const auto i = static_cast<std::size_t>(Uniform01() * static_cast<double>(n));
  return i < n ? i : n - 1;  // (u·n rounds to n only for n beyond 2^53)
}

}  // namespace armbench::client
