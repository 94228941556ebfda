#include "scenarios/presets.h"

#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "controllers/proposed.h"
#include "controllers/proposed_known.h"
#include "scenarios/fault_presets.h"
#include "scenarios/scenario_params.h"

namespace armbench::scenarios {
namespace {

using controllers::ControllerConfig;
using controllers::Params;
using controllers::ProposedKnownParams;
using controllers::ProposedParams;
using scenes::FaultSegment;
using scenes::kForever;
using scenes::LinkSpec;
using scenes::ReferenceSpec;
using scenes::SceneKind;

constexpr double kPi = std::numbers::pi;

/// A preset: its scenario and its tunings of the laws.
struct Preset {
  Scenario scenario;
  std::vector<ControllerConfig> tunings;  ///< the laws it runs with other than their defaults
};

// The paper's tuning of the proposed law with the known-direction laws taking its k, λ1, σ2 and
// core form, so that a comparison changes one thing: proposed_known drops ħ (ru2), song_huang
// also takes ν = 0.5 constant and drops the ½‖q̇‖‖s‖ term (Remark 7). `known_k`: the
// known-direction laws' own k, where they need another.
std::vector<ControllerConfig> LawTunings(const ProposedParams& proposed,
                                         std::optional<double> known_k = std::nullopt) {
  auto known = [&](ProposedKnownParams law) {
    law.k = known_k.value_or(proposed.k);
    law.lambda1 = proposed.lambda1;
    law.sigma2 = proposed.sigma2;
    law.core.kind = proposed.core.kind;
    return Params(law);
  };
  return {{"proposed", Params(proposed)},
          {"proposed_known", known(ProposedKnownParams{})},
          {"song_huang", known(controllers::SongHuangDefaults())}};
}

FaultSegment Segment(double t_start, double t_end, std::string rho, std::string epsilon) {
  return FaultSegment{t_start, t_end, std::move(rho), std::move(epsilon)};
}

// The fault time t_fault: where every actuator's first segment ends and its second starts.
void BindFaultTime(Scenario& s) {
  for (std::size_t i = 0; i < s.faults.actuators.size(); ++i) {
    std::vector<FaultSegment>& segments = s.faults.actuators[i].segments;
    const std::string at = absl::StrCat("faults.actuators.", i, ".segments.");
    segments[0].t_end = BindField(s, absl::StrCat(at, "0.t_end"), "t_fault");
    segments[1].t_start = BindField(s, absl::StrCat(at, "1.t_start"), "t_fault");
  }
}

// Section V-B: the 3-DOF arm of Table I, planar in the vertical (x, y) plane.
Preset PaperArm3() {
  Preset p;
  Scenario& s = p.scenario;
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
  const double jump = DeclareParam(s, "t_fault", 5.0);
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
  BindFaultTime(s);

  // q_d = (0.5 + 0.5 sin t, 0.5 − 0.5 cos t, 0.5 − 0.5 sin t).
  s.reference.kind = ReferenceSpec::Kind::kSinusoid;
  s.reference.sinusoids = {{0.5, 0.5, 1.0, 0.0}, {0.5, 0.5, 1.0, -kPi / 2}, {0.5, 0.5, 1.0, kPi}};

  // Section V-B: k = 100, σ1 = 0.1, λ1 = 20, ν = 0.5·e^(−0.5t), ħ = exp(0.07ζ²)cos(0.1πζ),
  // θ̂(0) = 0; the paper gives no σ2 nor ζ(0) for the robot: 0.1 and 1 as in its Section IV
  // example. These are the proposed law's library defaults.
  p.tunings = LawTunings(ProposedParams{});

  // The step is the finding of docs/choices.md: at dt = 1e-4 the Nussbaum transient overshoots
  // (ζ → 11.6, |ħ| ≈ 1e4) and the discrete loop diverges at t ≈ 0.04 s; from dt = 5e-5 down it
  // completes, and at 1e-5 ζ and the tail error are within 0.3% / 15% of their dt → 0 values.
  // Samples every 1 ms (decimation 100) are plenty for the figures.
  s.options.dt = 1e-5;
  s.options.decimation = 100;
  s.options.duration = 20.0;

  // (Alpha): the paper's α for Assumption 4, measured along the run (docs/choices.md: it dips
  // below zero between t ≈ 1.4 and 3.1 s of this run).
  s.options.controllability.alpha = AlphaKind::kMatrix;
  s.options.controllability.alpha_entries = {
      "0.6+0.05*sin(t)", "0.01*sin(q1)",    "0",             //
      "0.01*sin(q1)",    "0.2+0.05*cos(t)", "0.01*sin(q2)",  //
      "0",               "0.01*sin(q2)",    "0.2-0.05*tanh(t)"};
  return p;
}

// Section IV-B: the numerical example (afs1), b = ±1, the jump fault at t = 3 s.
Preset PaperMimo2(double polarity) {
  Preset p;
  Scenario& s = p.scenario;
  const bool reversed = polarity < 0;
  s.name = reversed ? "paper-mimo2-reversed" : "paper-mimo2";
  s.description = absl::StrCat(
      "Section IV-B: 2-D MIMO example (afs1) with b = ", reversed ? "-1 (reversed actuators)" : "+1",
      ", PLOE jumping at t = 3 s, 20 s");
  s.scene.kind = SceneKind::kPaperMimo2;
  s.scene.q0 = Eigen::Vector2d(0.2, 0.1);
  s.scene.dq0 = Eigen::Vector2d::Zero();

  const double jump = DeclareParam(s, "t_fault", 3.0);
  s.faults.polarity = polarity;
  s.faults.actuators = {
      {{Segment(0, jump, "0.9+0.1*sin(t)", "0.02*tanh(2*t)"),
        Segment(jump, kForever, "0.8+0.2*sin(t)", "0.02*tanh(2*t)")}},
      {{Segment(0, jump, "1-0.2*tanh(t)", "0.02*cos(3*t)"),
        Segment(jump, kForever, "0.2", "0.02*cos(3*t)")}},
  };
  // d = [0.05·x11·x21·sin t; 0.05·x12·x22·sin t] with x1 = q, x2 = q̇.
  s.faults.disturbances = {"0.05*q1*dq1*sin(t)", "0.05*q2*dq2*sin(t)"};
  BindFaultTime(s);

  // y* = (0.2 + 0.2 cos t, 0.25 + 0.25 sin t).
  s.reference.kind = ReferenceSpec::Kind::kSinusoid;
  s.reference.sinusoids = {{0.2, 0.2, 1.0, kPi / 2}, {0.25, 0.25, 1.0, 0.0}};

  // Section IV-B: k = 100, σ1 = 1, σ2 = 0.1, λ1 = 10, ħ = exp(0.07ζ²)cos(0.1πζ),
  // ν = 0.5e^(−0.5t), ζ(0) = 1, θ̂(0) = 0, φ*_f = ‖x1‖‖x2‖ + ‖x2‖ + 1.
  ProposedParams proposed;
  proposed.k = 100.0;
  proposed.sigma1 = 1.0;
  proposed.sigma2 = 0.1;
  proposed.lambda1 = 10.0;
  proposed.zeta0 = 1.0;
  proposed.theta_hat0 = 0.0;
  proposed.core.kind = controllers::CoreFunctionKind::kMimo;
  p.tunings = LawTunings(proposed);

  // b = +1 diverges at dt = 2e-4 and completes from 1e-4 down (docs/choices.md); 1e-5 keeps the
  // same margin to the stiff Nussbaum transient as the arm.
  s.options.dt = 1e-5;
  s.options.decimation = 100;
  s.options.duration = 20.0;

  // (exa2): the paper's α for Assumption 4, measured along the run.
  s.options.controllability.alpha = AlphaKind::kMatrix;
  s.options.controllability.alpha_entries = {"1+0.1*sin(t)", "0.1*sin(q1)",  //
                                             "0.1*sin(q1)", "0.4+0.1*cos(t)"};
  return p;
}

// paper-arm3 with a payload jump at the tip at t_fault, on top of its faults: a compact mass
// (a solid sphere of radius 0.1 m) at the last link's end, (1, 0, 0) in its frame. Its mass is a
// function of `severity` written once, in the bindings: 1 kg per unit of severity, twice the
// link's own 0.5 kg at severity 1.
Preset PaperArm3Payload() {
  Preset p = PaperArm3();
  Scenario& s = p.scenario;
  s.name = "paper-arm3-payload";
  s.description =
      "paper-arm3 with a 1 kg x severity payload attached at the tip at t_fault = 5 s";
  DeclareParam(s, "severity", kDefaultSeverity);
  scenes::PayloadSpec payload;
  payload.t = BindField(s, "scene.payloads.0.t", "t_fault");
  const std::string mass = "1.0*severity";  // [kg]
  payload.mass = BindField(s, "scene.payloads.0.mass", mass);
  payload.com = Eigen::Vector3d(1.0, 0.0, 0.0);
  // A solid sphere: I = 2/5·m·r² about each axis, r = 0.1 m.
  const char* const kAxes[] = {"x", "y", "z"};
  Eigen::Vector3d inertia;
  for (int k = 0; k < 3; ++k) {
    inertia[k] = BindField(s, absl::StrCat("scene.payloads.0.inertia_diag.", kAxes[k]),
                      absl::StrCat("0.4*(", mass, ")*0.1^2"));
  }
  payload.inertia = inertia.asDiagonal();
  s.scene.payloads = {payload};
  return p;
}

// The paper's fault pattern (Section V-B) on a real arm: every actuator loses effectiveness
// (PLOE) and jumps to a worse level at t = `jump`, with a smooth bias ε and a velocity-dependent
// disturbance τ_d; the reference is a joint-space sinusoid about `centre` kept inside the joint
// limits (amplitude ≤ 0.3 rad, checked in tests/scenarios/presets_test.cc).
void RealArmFaults(Scenario& s, const std::vector<double>& centre, double bias, double disturbance,
                   double jump) {
  const int m = static_cast<int>(centre.size());
  s.faults.polarity = 1.0;
  s.faults.actuators.clear();
  s.faults.disturbances.clear();
  s.reference.kind = ReferenceSpec::Kind::kSinusoid;
  s.reference.sinusoids.clear();
  for (int i = 0; i < m; ++i) {
    const int j = i + 1;
    // ρ before the jump between 0.8 and 1, after it between 0.3 and 0.6 (the paper's 0.2–0.8).
    const std::string before = i % 2 == 0 ? "0.9+0.1*sin(t)" : "1-0.2*tanh(t)";
    const std::string after = absl::StrCat(0.45 - 0.05 * (i % 3), i % 2 == 0 ? "+0.1*cos(t)" : "-0.1*sin(t)");
    const std::string epsilon = absl::StrCat(bias, i % 2 == 0 ? "*tanh(2*t)" : "*cos(t)");
    s.faults.actuators.push_back(
        {{Segment(0, jump, before, epsilon), Segment(jump, kForever, after, epsilon)}});
    s.faults.disturbances.push_back(
        absl::StrCat(disturbance, "*dq", j, i % 2 == 0 ? "*sin(t)" : "*cos(t)"));
    s.reference.sinusoids.push_back({centre[i], 0.3, 1.0, kPi / 4 * i});
  }
}

// The URDF arms' tunings (docs/choices.md): a Nussbaum search from ζ(0) = 1 spins their light
// wrists up and diverges; ζ(0) = 5.5 starts in the lobe ħ < 0 and σ1 = 0.01 keeps it there;
// k = 50 with λ1 = 10 is stable on the Panda from dt = 5e-5 down. Without ħ the known-direction
// laws need k = 100 to hold the arms' heavy shoulders.
std::vector<ControllerConfig> UrdfArmTunings() {
  ProposedParams proposed;
  proposed.k = 50.0;
  proposed.lambda1 = 10.0;
  proposed.sigma1 = 0.01;
  proposed.zeta0 = 5.5;
  proposed.core.kind = controllers::CoreFunctionKind::kRobot;
  return LawTunings(proposed, /*known_k=*/100.0);
}

// The Franka Emika Panda (models/panda.urdf: Gaz et al. 2019) about Franka's "ready" pose.
Preset Panda7Faults() {
  Preset p;
  Scenario& s = p.scenario;
  s.name = "panda7-faults";
  s.description =
      "Franka Panda (URDF, Gaz et al. 2019 dynamics) under PLOE + bias faults jumping at t = 5 s, "
      "joint sinusoids about the ready pose, 10 s";
  s.scene.kind = SceneKind::kArm;
  s.scene.arm.links.clear();
  s.scene.arm.model = "panda";
  s.scene.arm.gravity = Eigen::Vector3d(0.0, 0.0, -9.81);
  const std::vector<double> ready = {0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4};
  s.scene.q0 = Eigen::Map<const Eigen::VectorXd>(ready.data(), 7);
  s.scene.dq0 = Eigen::VectorXd::Zero(7);
  RealArmFaults(s, ready, 0.2, 0.05, 5.0);

  // The step-size study (docs/choices.md): the proposed law diverges at
  // dt = 1e-4 (the light wrist, M⁻¹₇₇ ≈ 200 /kg·m², sees |ħ|·k·dt·M⁻¹ > 2) and completes from
  // 5e-5 down; max_abs_e_tail 0.0222 / 0.0230 / 0.0231 rad at 5e-5 / 2e-5 / 1e-5, so 2e-5 is
  // within 0.2% of the small-step limit. ζ(0) = 5.5 (ħ = −1.3, inside the lobe b = +1 needs):
  // from ζ(0) = 1 the Nussbaum search on the wrist overshoots to |ħ| > 300 within 1 ms and
  // diverges at every dt down to 2e-6. σ1 = 0.01 keeps ζ in that lobe (ζ → 5.85).
  // The tuning: proposed k = 50, λ1 = 10, σ1 = 0.01, ζ(0) = 5.5; the known-direction laws k = 100.
  p.tunings = UrdfArmTunings();
  s.options.dt = 2e-5;
  s.options.decimation = 50;  // samples at 1 kHz
  s.options.duration = 10.0;
  return p;
}

// The Universal Robots UR5 (models/ur5.urdf: UR's DH, masses and centres of mass). Its last
// link is a 0.19 kg flange: without the motors' reflected inertia (which URDF cannot express)
// M⁻¹₆₆ ≈ 7600 /kg·m² at q0, so the discrete loop is stiff: the known-direction laws with k = 100
// need dt ≤ 2e-6 (they diverge at 1e-5 with k = 20 and at 5e-6 with k = 50), and the proposed
// law dt = 1e-6 (it diverges at 2e-6; bench/urdf.yaml's ur5-proposed case sets it; see
// docs/choices.md). A short run keeps the cost down.
Preset Ur5Faults() {
  Preset p;
  Scenario& s = p.scenario;
  s.name = "ur5-faults";
  s.description =
      "UR5 (URDF, UR's published DH and masses) under PLOE + bias faults jumping at t = 2 s, "
      "joint sinusoids about a bent pose, 4 s at dt = 2e-6";
  s.scene.kind = SceneKind::kArm;
  s.scene.arm.links.clear();
  s.scene.arm.model = "ur5";
  s.scene.arm.gravity = Eigen::Vector3d(0.0, 0.0, -9.81);
  const std::vector<double> bent = {0.0, -kPi / 2, kPi / 2, -kPi / 2, -kPi / 2, 0.0};
  s.scene.q0 = Eigen::Map<const Eigen::VectorXd>(bent.data(), 6);
  s.scene.dq0 = Eigen::VectorXd::Zero(6);
  RealArmFaults(s, bent, 0.2, 0.05, 2.0);

  // The Panda's tuning; the default law is the registry's, which diverges here: run
  // proposed_known or song_huang (bench/urdf.yaml).
  p.tunings = UrdfArmTunings();
  s.options.dt = 2e-6;
  s.options.decimation = 500;  // samples at 1 kHz
  s.options.duration = 4.0;
  return p;
}

// `row`'s parameters among `tunings`, else its library defaults.
const Params& TuningAmong(const std::vector<ControllerConfig>& tunings,
                          const controllers::ControllerRow& row) {
  for (const ControllerConfig& t : tunings) {
    if (t.name == row.name) return t.params;
  }
  return row.defaults;
}

// Every preset runs the registry's default law with its own tuning of it.
std::vector<Preset> BuildCatalogue() {
  std::vector<Preset> presets = {PaperArm3(), PaperMimo2(1.0), PaperMimo2(-1.0), Panda7Faults(),
                                 Ur5Faults()};
  // The fault classes beyond (af) on paper-arm3, at their default severity (a parameter).
  for (const FaultClassPreset& c : FaultClassPresets()) {
    Preset p = PaperArm3();
    p.scenario.name = std::string(c.name);
    p.scenario.description = std::string(c.description);
    DeclareParam(p.scenario, "severity", kDefaultSeverity);
    c.apply(p.scenario);
    presets.push_back(std::move(p));
  }
  presets.push_back(PaperArm3Payload());
  const controllers::ControllerRow& law = controllers::Controllers().front();
  for (Preset& p : presets) p.scenario.controller = {law.name, TuningAmong(p.tunings, law)};
  return presets;
}

const std::vector<Preset>& Catalogue() {
  static const std::vector<Preset> presets = BuildCatalogue();
  return presets;
}

const Preset* Find(std::string_view name) {
  for (const Preset& p : Catalogue()) {
    if (p.scenario.name == name) return &p;
  }
  return nullptr;
}

}  // namespace

std::span<const Scenario> Presets() {
  static const std::vector<Scenario> scenarios = [] {
    std::vector<Scenario> out;
    for (const Preset& p : Catalogue()) out.push_back(p.scenario);
    return out;
  }();
  return scenarios;
}

absl::StatusOr<Scenario> FindPreset(std::string_view name) {
  if (const Preset* p = Find(name)) return p->scenario;
  std::vector<std::string> names;
  for (const Preset& p : Catalogue()) names.push_back(p.scenario.name);
  return absl::InvalidArgumentError(absl::StrCat("preset: unknown preset '", std::string(name),
                                                 "' (known: ", absl::StrJoin(names, ", "), ")"));
}

std::span<const ControllerConfig> PresetTunings(std::string_view preset) {
  const Preset* p = Find(preset);
  if (p == nullptr) return {};
  return p->tunings;
}

const Params& Tuning(const controllers::ControllerRow& row, std::string_view preset) {
  const Preset* p = Find(preset);
  return p == nullptr ? row.defaults : TuningAmong(p->tunings, row);
}

ControllerConfig DefaultController(std::string_view preset) {
  const controllers::ControllerRow& row = controllers::Controllers().front();
  return {row.name, Tuning(row, preset)};
}

absl::StatusOr<ControllerConfig> TunedController(std::string_view name, std::string_view preset,
                                                 const base::FieldPath& path) {
  auto row = controllers::FindController(name, path);
  if (!row.ok()) return row.status();
  return ControllerConfig{(*row)->name, Tuning(**row, preset)};
}

}  // namespace armbench::scenarios
