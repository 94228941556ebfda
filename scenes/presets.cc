#include "scenes/presets.h"

#include <numbers>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace armbench::scenes {
namespace {

constexpr double kPi = std::numbers::pi;

FaultSegment Segment(double t_start, double t_end, std::string rho, std::string epsilon) {
  return FaultSegment{t_start, t_end, std::move(rho), std::move(epsilon)};
}

// Section V-B: the 3-DOF arm of Table I, planar in the vertical (x, y) plane.
Scenario PaperArm3() {
  Scenario s;
  s.name = "paper-arm3";
  s.description =
      "Section V-B: 3-DOF planar arm of Table I, PLOE + bias faults jumping at t = 5 s, 20 s";
  s.scene.kind = SceneKind::kArm;
  const double inertia[3] = {1.5, 1.0, 0.5};  // about the COM [kg·m²]; only Izz is excited
  for (double izz : inertia) {
    s.scene.arm.links.push_back(LinkSpec{.mass = 0.5,
                                         .length = 1.0,
                                         .com_offset = 0.5,
                                         .inertia_diag = Eigen::Vector3d(izz, izz, izz),
                                         .joint_axis = Eigen::Vector3d::UnitZ()});
  }
  s.scene.arm.gravity = Eigen::Vector3d(0.0, -9.81, 0.0);
  s.scene.q0 = Eigen::Vector3d(0.5, 0.1, 0.12);
  s.scene.dq0 = Eigen::Vector3d::Zero();

  // ρ(t), ε(t) of Section V-B; the paper's (0, 5] / (5, ∞) become [0, 5) / [5, ∞).
  const double jump = 5.0;
  s.faults.polarity = 1.0;
  s.faults.actuators = {
      {{Segment(0, jump, "1-0.2*tanh(t)", "0.01*tanh(2*t)"),
        Segment(jump, kForever, "0.8+0.05*sin(t)", "0.01*tanh(2*t)")}},
      {{Segment(0, jump, "0.9+0.1*sin(t)", "0.01*cos(t)"),
        Segment(jump, kForever, "0.2+0.05*cos(t)", "0.01*cos(t)")}},
      {{Segment(0, jump, "0.9+0.1*cos(t)", "0.01*sin(3*t)"),
        Segment(jump, kForever, "0.2-0.05*tanh(t)", "0.01*sin(3*t)")}},
  };
  s.faults.disturbances = {"0.02*dq1*sin(t)", "0.02*dq2*cos(t)", "0.02*dq3*sin(t)"};

  // q_d = (0.5 + 0.5 sin t, 0.5 − 0.5 cos t, 0.5 − 0.5 sin t).
  s.reference.kind = ReferenceSpec::Kind::kSinusoid;
  s.reference.sinusoids = {{0.5, 0.5, 1.0, 0.0}, {0.5, 0.5, 1.0, -kPi / 2}, {0.5, 0.5, 1.0, kPi}};

  // The controllers' tuning for this preset (Section V-B) is in their registry rows.
  s.controller = controllers::DefaultController(s.name);

  // The step is the finding of docs/choices.md: at dt = 1e-4 the Nussbaum transient overshoots
  // (ζ → 11.6, |ħ| ≈ 1e4) and the discrete loop diverges at t ≈ 0.04 s; from dt = 5e-5 down it
  // completes, and at 1e-5 ζ and the tail error are within 0.3% / 15% of their dt → 0 values.
  // Samples every 1 ms (decimation 100) are plenty for the figures.
  s.options.dt = 1e-5;
  s.options.decimation = 100;
  s.options.duration = 20.0;
  return s;
}

// Section IV-B: the numerical example (afs1), b = ±1, the jump fault at t = 3 s.
Scenario PaperMimo2(double polarity) {
  Scenario s;
  const bool reversed = polarity < 0;
  s.name = reversed ? "paper-mimo2-reversed" : "paper-mimo2";
  s.description = absl::StrCat(
      "Section IV-B: 2-D MIMO example (afs1) with b = ", reversed ? "-1 (reversed actuators)" : "+1",
      ", PLOE jumping at t = 3 s, 20 s");
  s.scene.kind = SceneKind::kPaperMimo2;
  s.scene.q0 = Eigen::Vector2d(0.2, 0.1);
  s.scene.dq0 = Eigen::Vector2d::Zero();

  const double jump = 3.0;
  s.faults.polarity = polarity;
  s.faults.actuators = {
      {{Segment(0, jump, "0.9+0.1*sin(t)", "0.02*tanh(2*t)"),
        Segment(jump, kForever, "0.8+0.2*sin(t)", "0.02*tanh(2*t)")}},
      {{Segment(0, jump, "1-0.2*tanh(t)", "0.02*cos(3*t)"),
        Segment(jump, kForever, "0.2", "0.02*cos(3*t)")}},
  };
  // d = [0.05·x11·x21·sin t; 0.05·x12·x22·sin t] with x1 = q, x2 = q̇.
  s.faults.disturbances = {"0.05*q1*dq1*sin(t)", "0.05*q2*dq2*sin(t)"};

  // y* = (0.2 + 0.2 cos t, 0.25 + 0.25 sin t).
  s.reference.kind = ReferenceSpec::Kind::kSinusoid;
  s.reference.sinusoids = {{0.2, 0.2, 1.0, kPi / 2}, {0.25, 0.25, 1.0, 0.0}};

  // The controllers' tuning for this preset (Section IV-B) is in their registry rows.
  s.controller = controllers::DefaultController(s.name);

  // b = +1 diverges at dt = 2e-4 and completes from 1e-4 down (docs/choices.md); 1e-5 keeps the
  // same margin to the stiff Nussbaum transient as the arm.
  s.options.dt = 1e-5;
  s.options.decimation = 100;
  s.options.duration = 20.0;
  return s;
}

const std::vector<Scenario>& Catalogue() {
  static const std::vector<Scenario> presets = {PaperArm3(), PaperMimo2(1.0), PaperMimo2(-1.0)};
  return presets;
}

}  // namespace

std::span<const Scenario> Presets() { return Catalogue(); }

absl::StatusOr<Scenario> FindPreset(std::string_view name) {
  std::vector<std::string> names;
  for (const Scenario& s : Catalogue()) {
    if (s.name == name) return s;
    names.push_back(s.name);
  }
  return absl::InvalidArgumentError(absl::StrCat("preset: unknown preset '", std::string(name),
                                                 "' (known: ", absl::StrJoin(names, ", "), ")"));
}

}  // namespace armbench::scenes
