#pragma once
// The actuator stages beyond the paper's (af), one small class per fault kind of
// scenes/fault_kinds.h. Each acts on one actuator's value over its window [t_start, t_end),
// keeps its own state, and Reset() returns it to the start of a run. The chain
// (scenes/actuator_chain.h) holds them by concrete type: no virtual call per value.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace armbench::scenes {

/// The window [t_start, t_end) of a stage, on actuator (or joint) `index` (0-based).
struct StageWindow {
  int index;
  double t_start;
  double t_end;
  bool Active(double t) const { return t >= t_start && t < t_end; }
};

/// ũ_i(t) = u_i(t − τ) in the window (u = 0 before t = 0), τ = steps·dt; the command itself
/// outside. The ring records every step, so the delayed value at onset is already u(t − τ).
class DelayStage {
 public:
  DelayStage(StageWindow window, int steps)
      : window_(window), ring_(static_cast<std::size_t>(steps) + 1, 0.0) {}
  void Reset() {
    std::fill(ring_.begin(), ring_.end(), 0.0);
    next_ = 0;
  }
  /// Once per physics step, in time order.
  double Step(double t, double u) {
    ring_[next_] = u;
    next_ = next_ + 1 == ring_.size() ? 0 : next_ + 1;
    // The slot written next is the oldest: u of `steps` steps ago.
    return window_.Active(t) ? ring_[next_] : u;
  }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  std::vector<double> ring_;
  std::size_t next_{0};
};

/// Dead zone of half-width w: 0 for |v| ≤ w, else v − w·sign(v).
class DeadZoneStage {
 public:
  DeadZoneStage(StageWindow window, double width) : window_(window), width_(width) {}
  void Reset() {}
  double Step(double t, double v) const {
    if (!window_.Active(t)) return v;
    if (std::abs(v) <= width_) return 0.0;
    return v > 0.0 ? v - width_ : v + width_;
  }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  double width_;
};

/// First-order lag T·ẏ = v − y, exact for v held over the step: y += (1 − e^(−dt/T))·(v − y).
/// Outside the window y follows v, so the lag starts from the actuator's output at onset (from
/// 0, at rest, when the window opens at t = 0).
class LagStage {
 public:
  LagStage(StageWindow window, double time_constant, double dt)
      : window_(window), gain_(-std::expm1(-dt / time_constant)) {}
  void Reset() { y_ = 0.0; }
  double Step(double t, double v) {
    y_ = window_.Active(t) ? y_ + gain_ * (v - y_) : v;
    return y_;
  }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  double gain_;
  double y_{0.0};
};

/// Rate limit: y moves at most r·dt from its previous value per step (from 0 when the window
/// opens at t = 0). Outside the window y follows v.
class RateLimitStage {
 public:
  RateLimitStage(StageWindow window, double rate, double dt)
      : window_(window), step_(rate * dt) {}
  void Reset() { y_ = 0.0; }
  double Step(double t, double v) {
    y_ = window_.Active(t) ? std::clamp(v, y_ - step_, y_ + step_) : v;
    return y_;
  }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  double step_;
  double y_{0.0};
};

/// Lock-in-place: in the window the output is `value`, or (value NaN) the value the actuator
/// gave at the onset step.
class LockStage {
 public:
  LockStage(StageWindow window, double value) : window_(window), value_(value) {}
  void Reset() { locked_ = false; }
  double Step(double t, double v) {
    if (!window_.Active(t)) {
      locked_ = false;
      return v;
    }
    if (!locked_) {
      held_ = std::isnan(value_) ? v : value_;
      locked_ = true;
    }
    return held_;
  }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  double value_;
  double held_{0.0};
  bool locked_{false};
};

/// Float: no output in the window.
class FloatStage {
 public:
  explicit FloatStage(StageWindow window) : window_(window) {}
  void Reset() {}
  double Step(double t, double v) const { return window_.Active(t) ? 0.0 : v; }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
};

/// Hard-over: the output is direction·limit in the window.
class HardOverStage {
 public:
  HardOverStage(StageWindow window, double level) : window_(window), level_(level) {}
  void Reset() {}
  double Step(double t, double v) const { return window_.Active(t) ? level_ : v; }
  const StageWindow& window() const { return window_; }

 private:
  StageWindow window_;
  double level_;
};

}  // namespace armbench::scenes
