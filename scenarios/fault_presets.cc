#include "scenarios/fault_presets.h"

#include <cmath>
#include <cstdint>

namespace armbench::scenarios {
namespace {

using scenes::SensedSignal;
using scenes::StageFault;

constexpr double kOnset = 5.0;  // paper-arm3's jump time [s]
constexpr double kForever = scenes::kForever;

// The magnitudes were probed with the proposed law on 2 s runs with the fault at 0.5 s: it
// rides out a joint stuck or floating for 0.2 s and diverges within 0.6 s of one stuck for
// 1 s; a 10 ms hard-over at 200 N·m it survives, 20 ms not; a 50 µs delay on every actuator it
// survives, 100 µs diverges at once.

// Joint 2 locked at its output at onset: for 0.2 s per unit of severity.
void Stuck(Scenario& s, double severity) {
  s.faults.actuator_faults.push_back(
      {"lock", 2, SensedSignal::kQ, kOnset, kOnset + 0.2 * severity, {std::nan("")}});
}

// Actuator 3 gives no torque: for 0.2 s per unit of severity.
void Floating(Scenario& s, double severity) {
  s.faults.actuator_faults.push_back(
      {"float", 3, SensedSignal::kQ, kOnset, kOnset + 0.2 * severity, {}});
}

// Actuator 3 driven to −200 N·m (the saturation this preset adds; the law's start-up transient
// stays within it) for 10 ms per unit of severity.
void HardOver(Scenario& s, double severity) {
  s.faults.saturation_limits = {200.0};
  s.faults.actuator_faults.push_back(
      {"hard_over", 3, SensedSignal::kQ, kOnset, kOnset + 0.01 * severity, {-1.0}});
}

// Every actuator's command 50 µs (5 physics steps) late per unit of severity, from the start.
void Delay(Scenario& s, double severity) {
  for (int joint = 1; joint <= 3; ++joint) {
    s.faults.actuator_faults.push_back(
        {"delay", joint, SensedSignal::kQ, 0.0, kForever, {5e-5 * severity}});
  }
}

// Gaussian noise of 1 mrad per unit of severity on every q from onset, a seed per joint.
void Noise(Scenario& s, double severity) {
  for (int joint = 1; joint <= 3; ++joint) {
    s.faults.sensor_faults.push_back({"noise", joint, SensedSignal::kQ, kOnset, kForever,
                                      {1e-3 * severity, static_cast<double>(joint)}});
  }
}

// A bias of 0.02 rad per unit of severity on q1 from onset.
void Bias(Scenario& s, double severity) {
  s.faults.sensor_faults.push_back(
      {"bias", 1, SensedSignal::kQ, kOnset, kForever, {0.02 * severity}});
}

constexpr FaultClassPreset kClasses[] = {
    {"paper-arm3-stuck", "paper-arm3 with joint 2 locked at its output at t = 5 s for 0.2 s",
     Stuck},
    {"paper-arm3-float", "paper-arm3 with actuator 3 floating (no torque) at t = 5 s for 0.2 s",
     Floating},
    {"paper-arm3-hard-over",
     "paper-arm3 with actuator 3 hard-over to -200 N·m at t = 5 s for 10 ms (saturation 200 N·m)",
     HardOver},
    {"paper-arm3-delay", "paper-arm3 with a 50 µs transport delay on every actuator", Delay},
    {"paper-arm3-noise", "paper-arm3 with 1 mrad Gaussian noise on every q from t = 5 s", Noise},
    {"paper-arm3-bias", "paper-arm3 with a 0.02 rad bias on the q1 sensor from t = 5 s", Bias},
};

}  // namespace

std::span<const FaultClassPreset> FaultClassPresets() { return kClasses; }

}  // namespace armbench::scenarios
