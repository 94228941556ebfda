#include "scenarios/fault_presets.h"

#include <cmath>
#include <cstdint>
#include <string>

#include "absl/strings/str_cat.h"
#include "scenarios/scenario_params.h"

namespace armbench::scenarios {
namespace {

using scenes::SensedSignal;
using scenes::StageFault;

constexpr double kForever = scenes::kForever;

// The magnitudes were probed with the proposed law on 2 s runs with the fault at 0.5 s: it
// rides out a joint stuck or floating for 0.2 s and diverges within 0.6 s of one stuck for
// 1 s; a 10 ms hard-over at 200 N·m it survives, 20 ms not; a 50 µs delay on every actuator it
// survives, 100 µs diverges at once.
//
// Each class declares `severity` (1 mild, 2 severe) and writes its severity-dependent values
// once, as bindings over it and paper-arm3's `t_fault` (its jump, 5 s): `--set
// params.severity=2` or a study axis over params.severity rescales them all.

// Adds `fault` as the next actuator (sensor) stage fault, its window [t_fault, t_fault +
// duration·severity) bound to the params; an empty `duration`: from t_fault on.
void AddWindowed(Scenario& s, StageFault fault, bool sensor, const std::string& duration) {
  std::vector<StageFault>& list = sensor ? s.faults.sensor_faults : s.faults.actuator_faults;
  const std::string at = absl::StrCat(sensor ? "faults.sensor_faults." : "faults.actuator_faults.",
                                      list.size(), ".");
  fault.t_start = BindField(s, at + "t_start", "t_fault");
  fault.t_end = duration.empty()
                    ? kForever
                    : BindField(s, at + "t_end", absl::StrCat("t_fault + ", duration, "*severity"));
  list.push_back(std::move(fault));
}

// The path of parameter `param` of the last stage fault of its list.
std::string LastFaultParam(const Scenario& s, bool sensor, const std::string& kind,
                           const std::string& param) {
  const std::size_t n = sensor ? s.faults.sensor_faults.size() : s.faults.actuator_faults.size();
  return absl::StrCat(sensor ? "faults.sensor_faults." : "faults.actuator_faults.", n - 1, ".",
                      kind, ".", param);
}

// Joint 2 locked at its output at t_fault: for 0.2 s per unit of severity.
void Stuck(Scenario& s) {
  AddWindowed(s, {"lock", 2, SensedSignal::kQ, 0, kForever, {std::nan("")}}, false, "0.2");
}

// Actuator 3 gives no torque at t_fault: for 0.2 s per unit of severity.
void Floating(Scenario& s) {
  AddWindowed(s, {"float", 3, SensedSignal::kQ, 0, kForever, {}}, false, "0.2");
}

// Actuator 3 driven to −200 N·m (the saturation this preset adds; the law's start-up transient
// stays within it) at t_fault for 10 ms per unit of severity.
void HardOver(Scenario& s) {
  s.faults.saturation_limits = {200.0};
  AddWindowed(s, {"hard_over", 3, SensedSignal::kQ, 0, kForever, {-1.0}}, false, "0.01");
}

// Every actuator's command 50 µs (5 physics steps) late per unit of severity, from the start.
void Delay(Scenario& s) {
  for (int joint = 1; joint <= 3; ++joint) {
    s.faults.actuator_faults.push_back({"delay", joint, SensedSignal::kQ, 0.0, kForever, {0.0}});
    s.faults.actuator_faults.back().params[0] =
        BindField(s, LastFaultParam(s, false, "delay", "tau"), "5e-5*severity");
  }
}

// Gaussian noise of 1 mrad per unit of severity on every q from t_fault, a seed per joint.
void Noise(Scenario& s) {
  for (int joint = 1; joint <= 3; ++joint) {
    AddWindowed(s, {"noise", joint, SensedSignal::kQ, 0, kForever, {0.0, double(joint)}}, true,
                "");
    s.faults.sensor_faults.back().params[0] =
        BindField(s, LastFaultParam(s, true, "noise", "std"), "1e-3*severity");
  }
}

// A bias of 0.02 rad per unit of severity on q1 from t_fault.
void Bias(Scenario& s) {
  AddWindowed(s, {"bias", 1, SensedSignal::kQ, 0, kForever, {0.0}}, true, "");
  s.faults.sensor_faults.back().params[0] =
      BindField(s, LastFaultParam(s, true, "bias", "bias"), "0.02*severity");
}

constexpr FaultClassPreset kClasses[] = {
    {"paper-arm3-stuck",
     "paper-arm3 with joint 2 locked at its output at t_fault = 5 s for 0.2 s x severity", Stuck},
    {"paper-arm3-float",
     "paper-arm3 with actuator 3 floating (no torque) at t_fault = 5 s for 0.2 s x severity",
     Floating},
    {"paper-arm3-hard-over",
     "paper-arm3 with actuator 3 hard-over to -200 N·m (saturation 200 N·m) at t_fault = 5 s for "
     "10 ms x severity",
     HardOver},
    {"paper-arm3-delay", "paper-arm3 with a 50 µs x severity transport delay on every actuator",
     Delay},
    {"paper-arm3-noise",
     "paper-arm3 with 1 mrad x severity Gaussian noise on every q from t_fault = 5 s", Noise},
    {"paper-arm3-bias", "paper-arm3 with a 0.02 rad x severity bias on the q1 sensor from t_fault = 5 s",
     Bias},
};

}  // namespace

std::span<const FaultClassPreset> FaultClassPresets() { return kClasses; }

}  // namespace armbench::scenarios
