#pragma once
// The sensor stages, one small class per sensor fault kind of scenes/fault_kinds.h. Each acts
// on one joint's measured q_i or q̇_i at the control ticks in its window [t_start, t_end), keeps
// its own state, and Reset() returns it to the start of a run. The chain
// (scenes/sensor_chain.h) holds them by concrete type: no virtual call per value.

#include <cmath>
#include <cstdint>

#include "base/split_mix64.h"
#include "scenes/actuator_stages.h"  // StageWindow

namespace armbench::scenes {

/// y = x + β.
class BiasStage {
 public:
  BiasStage(StageWindow window, double bias) : window_(window), bias_(bias) {}
  void Reset() {}
  double Step(double t, double x) const { return window_.Active(t) ? x + bias_ : x; }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  double bias_;
};

/// y = x + rate·(t − t_start).
class DriftStage {
 public:
  DriftStage(StageWindow window, double rate) : window_(window), rate_(rate) {}
  void Reset() {}
  double Step(double t, double x) const {
    return window_.Active(t) ? x + rate_ * (t - window_.t_start) : x;
  }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  double rate_;
};

/// y = x + σ·N(0, 1), one Box–Muller draw of its own SplitMix64 per tick in the window.
class NoiseStage {
 public:
  NoiseStage(StageWindow window, double std, std::uint64_t seed)
      : window_(window), std_(std), seed_(seed), rng_(seed) {}
  void Reset() { rng_ = base::SplitMix64(seed_); }
  double Step(double t, double x) { return window_.Active(t) ? rng_.Normal(x, std_) : x; }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  double std_;
  std::uint64_t seed_;
  base::SplitMix64 rng_;
};

/// y = quantum·round(x / quantum).
class QuantizationStage {
 public:
  QuantizationStage(StageWindow window, double quantum) : window_(window), quantum_(quantum) {}
  void Reset() {}
  double Step(double t, double x) const {
    return window_.Active(t) ? quantum_ * std::round(x / quantum_) : x;
  }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  double quantum_;
};

/// Frozen: in the window y is the last value before onset (the first tick's when the window
/// opens at the run's first tick).
class FrozenStage {
 public:
  explicit FrozenStage(StageWindow window) : window_(window) {}
  void Reset() { has_last_ = false; }
  double Step(double t, double x) {
    if (window_.Active(t) && has_last_) return last_;
    last_ = x;
    has_last_ = true;
    return x;
  }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  double last_{0.0};
  bool has_last_{false};
};

/// Dropout: in the window each tick's reading is lost with probability p (one uniform draw
/// per tick) and the last value is held.
class DropoutStage {
 public:
  DropoutStage(StageWindow window, double probability, std::uint64_t seed)
      : window_(window), probability_(probability), seed_(seed), rng_(seed) {}
  void Reset() {
    rng_ = base::SplitMix64(seed_);
    has_last_ = false;
  }
  double Step(double t, double x) {
    if (window_.Active(t) && rng_.Uniform01() < probability_ && has_last_) return last_;
    last_ = x;
    has_last_ = true;
    return x;
  }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  double probability_;
  std::uint64_t seed_;
  base::SplitMix64 rng_;
  double last_{0.0};
  bool has_last_{false};
};

}  // namespace armbench::scenes
