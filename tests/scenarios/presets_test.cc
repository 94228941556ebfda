#include "scenarios/presets.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>

#include <cmath>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "controllers/proposed.h"
#include "controllers/proposed_known.h"
#include "scenes/fault_model.h"
#include "scenes/plant_factory.h"
#include "scenes/reference.h"
#include "scenes/urdf_arm.h"
#include "tests/controllers/law_check.h"
#include "tests/scenes/planar_arm3_model.h"

namespace armbench::scenarios {
namespace {

using scenes::FaultModel;
using scenes::LinkSpec;
using scenes::Plant;
using scenes::Reference;
using scenes::SceneKind;
using scenes::Sinusoid;

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::UnorderedElementsAre;

Scenario PresetOrDie(std::string_view name) {
  absl::StatusOr<Scenario> s = FindPreset(name);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *s : Scenario{};
}

// ρ and u_a = b·ρ·u + ε at (t, zero state) for a unit control on every actuator.
void RhoAt(const Scenario& s, int m, double t, Eigen::VectorXd& rho, Eigen::VectorXd& ua) {
  absl::StatusOr<std::unique_ptr<FaultModel>> faults = FaultModel::Create(s.faults, m);
  ASSERT_TRUE(faults.ok()) << faults.status();
  rho.resize(m);
  ua.resize(m);
  const auto bad = (*faults)->Apply(t, Eigen::VectorXd::Zero(m), Eigen::VectorXd::Zero(m),
                                    Eigen::VectorXd::Ones(m), ua, rho);
  ASSERT_FALSE(bad.has_value()) << bad->name();
}

void ReferenceAt(const Scenario& s, int m, double t, Eigen::VectorXd& q, Eigen::VectorXd& dq) {
  absl::StatusOr<std::unique_ptr<Reference>> ref = Reference::Create(s.reference, m);
  ASSERT_TRUE(ref.ok()) << ref.status();
  q.resize(m);
  dq.resize(m);
  Eigen::VectorXd ddq(m);
  ASSERT_TRUE((*ref)->Evaluate(t, q, dq, ddq));
}

// A law's tuning for a preset.
template <class P>
const P& Tuning(std::string_view law, std::string_view preset) {
  auto row = controllers::FindController(law);
  EXPECT_TRUE(row.ok()) << row.status();
  return scenarios::Tuning(**row, preset).As<P>();
}

TEST(PresetsTest, EveryTuningNamesALawAndEveryPresetRunsTheDefaultLawTuned) {
  for (const Scenario& s : Presets()) {
    for (const controllers::ControllerConfig& t : PresetTunings(s.name)) {
      EXPECT_TRUE(controllers::FindController(t.name).ok()) << s.name << ": " << t.name;
    }
    EXPECT_EQ(s.controller.name, controllers::Controllers().front().name) << s.name;
  }
}

// (Each law's defaults: tests/controllers/registry_test.cc.)
TEST(PresetsTest, EveryTuningBuildsAndRuns) {
  for (const Scenario& s : Presets()) {
    for (const controllers::ControllerConfig& t : PresetTunings(s.name)) {
      SCOPED_TRACE(s.name);
      auto row = controllers::FindController(t.name);
      ASSERT_TRUE(row.ok()) << row.status();
      controllers::testing::ExpectBuildsAndRuns(**row, t.params);
    }
  }
}

TEST(PresetsTest, ThePaperPresetsAndTheUrdfArmPresetsExist) {
  std::vector<std::string> names;
  for (const Scenario& s : Presets()) names.push_back(s.name);
  EXPECT_THAT(names, UnorderedElementsAre("paper-arm3", "paper-mimo2", "paper-mimo2-reversed",
                                          "panda7-faults", "ur5-faults", "paper-arm3-stuck",
                                          "paper-arm3-float", "paper-arm3-hard-over",
                                          "paper-arm3-delay", "paper-arm3-noise",
                                          "paper-arm3-bias", "paper-arm3-payload"));
}

// paper-arm3-payload is paper-arm3 (same faults, law and tuning) with one payload at the tip at
// t_fault; its fields hold the bindings' values at the default params (severity 1).
TEST(PresetsTest, ThePayloadPresetIsPaperArm3WithAPayloadAtTheFaultTime) {
  auto arm3 = FindPreset("paper-arm3");
  auto loaded = FindPreset("paper-arm3-payload");
  ASSERT_TRUE(arm3.ok() && loaded.ok());
  EXPECT_EQ(loaded->params, (std::map<std::string, double>{{"severity", 1.0}, {"t_fault", 5.0}}));
  ASSERT_EQ(loaded->scene.payloads.size(), 1u);
  const scenes::PayloadSpec& p = loaded->scene.payloads[0];
  EXPECT_EQ(p.t, 5.0);
  EXPECT_EQ(p.mass, 1.0);
  EXPECT_EQ(p.com, Eigen::Vector3d(1.0, 0.0, 0.0));
  const Eigen::Matrix3d sphere = Eigen::Vector3d::Constant(0.4 * 1.0 * 0.1 * 0.1).asDiagonal();
  EXPECT_LT((p.inertia - sphere).cwiseAbs().maxCoeff(), 1e-18);  // 2/5·m·r², r = 0.1 m
  EXPECT_EQ(loaded->bindings.at("scene.payloads.0.mass"), "1.0*severity");
  EXPECT_TRUE(arm3->scene.payloads.empty());
  EXPECT_EQ(loaded->faults.actuators.size(), arm3->faults.actuators.size());
  EXPECT_EQ(loaded->controller.name, arm3->controller.name);
  for (const auto& [path, expression] : arm3->bindings) {
    EXPECT_EQ(loaded->bindings.at(path), expression) << path;
  }
}

// The URDF arms' references stay inside the joint limits of their models, with the faults of
// the paper's pattern on every actuator (a jump at t_jump) and a disturbance per joint.
TEST(PresetsTest, UrdfArmPresetsTrackInsideTheJointLimitsUnderPaperStyleFaults) {
  for (const char* name : {"panda7-faults", "ur5-faults"}) {
    auto s = FindPreset(name);
    ASSERT_TRUE(s.ok()) << s.status();
    auto chain = scenes::BuildChain(s->scene.arm);
    ASSERT_TRUE(chain.ok()) << chain.status();
    const std::size_t m = chain->links.size();
    ASSERT_EQ(s->reference.sinusoids.size(), m) << name;
    ASSERT_EQ(s->faults.actuators.size(), m) << name;
    ASSERT_EQ(s->faults.disturbances.size(), m) << name;
    for (std::size_t i = 0; i < m; ++i) {
      const Sinusoid& r = s->reference.sinusoids[i];
      EXPECT_GE(r.offset - std::abs(r.amplitude), chain->links[i].lower) << name << " joint " << i;
      EXPECT_LE(r.offset + std::abs(r.amplitude), chain->links[i].upper) << name << " joint " << i;
      EXPECT_GE(s->scene.q0[i], chain->links[i].lower);
      EXPECT_LE(s->scene.q0[i], chain->links[i].upper);
      const auto& segments = s->faults.actuators[i].segments;
      ASSERT_EQ(segments.size(), 2u);  // PLOE + bias, jumping once
      EXPECT_EQ(segments[0].t_end, segments[1].t_start);
    }
    EXPECT_EQ(s->scene.arm.gravity, Eigen::Vector3d(0, 0, -9.81));
  }
}

TEST(PresetsTest, UnknownPresetFailsNamingTheKnownOnes) {
  absl::StatusOr<Scenario> s = FindPreset("paper-arm7");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.status().message()),
              AllOf(HasSubstr("paper-arm7"), HasSubstr("paper-arm3"), HasSubstr("paper-mimo2"),
                    HasSubstr("paper-mimo2-reversed")));
}

TEST(PresetsTest, PaperArm3HasTheValuesOfSectionV) {
  const Scenario s = PresetOrDie("paper-arm3");
  ASSERT_EQ(s.scene.kind, SceneKind::kArm);
  ASSERT_EQ(s.scene.arm.links.size(), 3u);
  const double izz[3] = {1.5, 1.0, 0.5};  // Table I
  for (int i = 0; i < 3; ++i) {
    const LinkSpec& l = s.scene.arm.links[static_cast<std::size_t>(i)];
    EXPECT_DOUBLE_EQ(l.mass, 0.5);
    EXPECT_DOUBLE_EQ(l.length, 1.0);
    EXPECT_DOUBLE_EQ(l.com_offset, 0.5);
    EXPECT_DOUBLE_EQ(l.inertia_diag.z(), izz[i]);
  }
  EXPECT_EQ(s.scene.q0, Eigen::Vector3d(0.5, 0.1, 0.12));
  EXPECT_EQ(s.scene.dq0, Eigen::Vector3d::Zero());
  EXPECT_DOUBLE_EQ(s.faults.polarity, 1.0);

  // q_d(0) = [0.5 + 0.5 sin 0; 0.5 − 0.5 cos 0; 0.5 − 0.5 sin 0], q̇_d(0) = [0.5; 0; −0.5].
  Eigen::VectorXd q, dq;
  ReferenceAt(s, 3, 0.0, q, dq);
  EXPECT_NEAR(q[0], 0.5, 1e-15);
  EXPECT_NEAR(q[1], 0.0, 1e-15);
  EXPECT_NEAR(q[2], 0.5, 1e-15);
  EXPECT_NEAR(dq[0], 0.5, 1e-15);
  EXPECT_NEAR(dq[1], 0.0, 1e-15);
  EXPECT_NEAR(dq[2], -0.5, 1e-15);

  // After the jump at 5 s: ρ = diag{0.8 + 0.05 sin t, 0.2 + 0.05 cos t, 0.2 − 0.05 tanh t},
  // ε = [0.01 tanh 2t; 0.01 cos t; 0.01 sin 3t].
  const double t = 6.0;
  Eigen::VectorXd rho, ua;
  RhoAt(s, 3, t, rho, ua);
  EXPECT_NEAR(rho[0], 0.8 + 0.05 * std::sin(t), 1e-15);
  EXPECT_NEAR(rho[1], 0.2 + 0.05 * std::cos(t), 1e-15);
  EXPECT_NEAR(rho[2], 0.2 - 0.05 * std::tanh(t), 1e-15);
  EXPECT_NEAR(ua[0] - rho[0], 0.01 * std::tanh(2 * t), 1e-15);
  EXPECT_NEAR(ua[1] - rho[1], 0.01 * std::cos(t), 1e-15);
  EXPECT_NEAR(ua[2] - rho[2], 0.01 * std::sin(3 * t), 1e-15);

  // τ_d = [0.02 q̇1 sin t; 0.02 q̇2 cos t; 0.02 q̇3 sin t].
  absl::StatusOr<std::unique_ptr<FaultModel>> faults = FaultModel::Create(s.faults, 3);
  ASSERT_TRUE(faults.ok());
  Eigen::Vector3d d;
  (*faults)->Evaluate(t, Eigen::Vector3d::Zero(), Eigen::Vector3d(1.0, 2.0, 3.0), d);
  EXPECT_NEAR(d[0], 0.02 * 1.0 * std::sin(t), 1e-16);
  EXPECT_NEAR(d[1], 0.02 * 2.0 * std::cos(t), 1e-16);
  EXPECT_NEAR(d[2], 0.02 * 3.0 * std::sin(t), 1e-16);

  // Before the jump: ρ = diag{1 − 0.2 tanh t, 0.9 + 0.1 sin t, 0.9 + 0.1 cos t}, same ε.
  const double t_pre = 1.0;
  RhoAt(s, 3, t_pre, rho, ua);
  EXPECT_NEAR(rho[0], 1 - 0.2 * std::tanh(t_pre), 1e-15);
  EXPECT_NEAR(rho[1], 0.9 + 0.1 * std::sin(t_pre), 1e-15);
  EXPECT_NEAR(rho[2], 0.9 + 0.1 * std::cos(t_pre), 1e-15);
  EXPECT_NEAR(ua[0] - rho[0], 0.01 * std::tanh(2 * t_pre), 1e-15);
  EXPECT_NEAR(ua[1] - rho[1], 0.01 * std::cos(t_pre), 1e-15);
  EXPECT_NEAR(ua[2] - rho[2], 0.01 * std::sin(3 * t_pre), 1e-15);

  // The controllers' tuning for this preset lives with it.
  const auto& proposed = Tuning<controllers::ProposedParams>("proposed", s.name);
  EXPECT_EQ(s.controller.name, "proposed");
  EXPECT_DOUBLE_EQ(s.controller.params.As<controllers::ProposedParams>().k, proposed.k);
  EXPECT_DOUBLE_EQ(proposed.k, 100.0);
  EXPECT_DOUBLE_EQ(proposed.lambda1, 20.0);
  EXPECT_DOUBLE_EQ(proposed.sigma1, 0.1);
  EXPECT_DOUBLE_EQ(proposed.theta_hat0, 0.0);
  EXPECT_EQ(proposed.nu.kind, controllers::NuKind::kExp);
  EXPECT_DOUBLE_EQ(proposed.nu.nu0, 0.5);
  EXPECT_DOUBLE_EQ(proposed.nu.c, 0.5);
  EXPECT_TRUE(proposed.core.include_s_term);
  // The baseline (Remark 7): the same k, λ1, but ν = 0.5 constant and no ½‖q̇‖‖s‖ term.
  const auto& song_huang = Tuning<controllers::ProposedKnownParams>("song_huang", s.name);
  EXPECT_DOUBLE_EQ(song_huang.k, 100.0);
  EXPECT_DOUBLE_EQ(song_huang.lambda1, 20.0);
  EXPECT_EQ(song_huang.nu.kind, controllers::NuKind::kConstant);
  EXPECT_DOUBLE_EQ(song_huang.nu.nu0, 0.5);
  EXPECT_FALSE(song_huang.core.include_s_term);
  EXPECT_EQ(song_huang.core.kind, controllers::CoreFunctionKind::kRobot);
  const auto& known = Tuning<controllers::ProposedKnownParams>("proposed_known", s.name);
  EXPECT_TRUE(known.core.include_s_term);
  EXPECT_EQ(known.nu.kind, controllers::NuKind::kExp);
}

TEST(PresetsTest, PaperMimo2HasTheValuesOfSectionIV) {
  const Scenario s = PresetOrDie("paper-mimo2");
  ASSERT_EQ(s.scene.kind, SceneKind::kPaperMimo2);
  EXPECT_EQ(s.scene.q0, Eigen::Vector2d(0.2, 0.1));
  EXPECT_EQ(s.scene.dq0, Eigen::Vector2d::Zero());
  EXPECT_DOUBLE_EQ(s.faults.polarity, 1.0);

  // y*(0) = [0.2 + 0.2 cos 0; 0.25 + 0.25 sin 0] = [0.4; 0.25], ẏ*(0) = [0; 0.25].
  Eigen::VectorXd q, dq;
  ReferenceAt(s, 2, 0.0, q, dq);
  EXPECT_NEAR(q[0], 0.4, 1e-15);
  EXPECT_NEAR(q[1], 0.25, 1e-15);
  EXPECT_NEAR(dq[0], 0.0, 1e-15);
  EXPECT_NEAR(dq[1], 0.25, 1e-15);

  // After the jump at 3 s: ρ = diag{0.8 + 0.2 sin t, 0.2}.
  const double t = 4.0;
  Eigen::VectorXd rho, ua;
  RhoAt(s, 2, t, rho, ua);
  EXPECT_NEAR(rho[0], 0.8 + 0.2 * std::sin(t), 1e-15);
  EXPECT_DOUBLE_EQ(rho[1], 0.2);
  EXPECT_NEAR(ua[0] - rho[0], 0.02 * std::tanh(2 * t), 1e-15);
  EXPECT_NEAR(ua[1] - rho[1], 0.02 * std::cos(3 * t), 1e-15);

  // Before the jump: ρ = diag{0.9 + 0.1 sin t, 1 − 0.2 tanh t}.
  const double t_pre = 1.0;
  RhoAt(s, 2, t_pre, rho, ua);
  EXPECT_NEAR(rho[0], 0.9 + 0.1 * std::sin(t_pre), 1e-15);
  EXPECT_NEAR(rho[1], 1 - 0.2 * std::tanh(t_pre), 1e-15);

  // d = [0.05 x11 x21 sin t; 0.05 x12 x22 sin t] with x1 = q, x2 = q̇.
  absl::StatusOr<std::unique_ptr<FaultModel>> faults = FaultModel::Create(s.faults, 2);
  ASSERT_TRUE(faults.ok());
  Eigen::Vector2d d;
  (*faults)->Evaluate(t, Eigen::Vector2d(0.3, -0.7), Eigen::Vector2d(1.5, 2.5), d);
  EXPECT_NEAR(d[0], 0.05 * 0.3 * 1.5 * std::sin(t), 1e-16);
  EXPECT_NEAR(d[1], 0.05 * -0.7 * 2.5 * std::sin(t), 1e-16);
  const auto& proposed = Tuning<controllers::ProposedParams>("proposed", s.name);
  const auto& song_huang = Tuning<controllers::ProposedKnownParams>("song_huang", s.name);
  EXPECT_EQ(proposed.core.kind, controllers::CoreFunctionKind::kMimo);
  EXPECT_EQ(song_huang.nu.kind, controllers::NuKind::kConstant);
  EXPECT_DOUBLE_EQ(song_huang.lambda1, 10.0);

  EXPECT_DOUBLE_EQ(proposed.k, 100.0);
  EXPECT_DOUBLE_EQ(proposed.lambda1, 10.0);
  EXPECT_DOUBLE_EQ(proposed.sigma1, 1.0);
  EXPECT_DOUBLE_EQ(proposed.sigma2, 0.1);
  EXPECT_DOUBLE_EQ(proposed.zeta0, 1.0);
  EXPECT_DOUBLE_EQ(proposed.theta_hat0, 0.0);
}

TEST(PresetsTest, ReversedMimo2DiffersOnlyInPolarity) {
  const Scenario plus = PresetOrDie("paper-mimo2");
  const Scenario minus = PresetOrDie("paper-mimo2-reversed");
  EXPECT_DOUBLE_EQ(minus.faults.polarity, -1.0);
  EXPECT_EQ(minus.scene.q0, plus.scene.q0);
  EXPECT_EQ(minus.faults.actuators.size(), plus.faults.actuators.size());
  EXPECT_EQ(minus.faults.disturbances, plus.faults.disturbances);
  const auto& p_minus = Tuning<controllers::ProposedParams>("proposed", minus.name);
  const auto& p_plus = Tuning<controllers::ProposedParams>("proposed", plus.name);
  EXPECT_DOUBLE_EQ(p_minus.k, p_plus.k);
  EXPECT_DOUBLE_EQ(p_minus.sigma1, p_plus.sigma1);

  Eigen::VectorXd rho, ua;
  RhoAt(minus, 2, 4.0, rho, ua);  // u_a = −ρ·1 + ε
  EXPECT_NEAR(ua[0], -rho[0] + 0.02 * std::tanh(8.0), 1e-15);
}

TEST(PresetsTest, ThePaperPresetsFaultsFirstSwitchAtTheirJumps) {
  const Scenario arm = PresetOrDie("paper-arm3");
  const Scenario mimo = PresetOrDie("paper-mimo2");
  auto arm_faults = FaultModel::Create(arm.faults, 3);
  auto mimo_faults = FaultModel::Create(mimo.faults, 2);
  ASSERT_TRUE(arm_faults.ok()) << arm_faults.status();
  ASSERT_TRUE(mimo_faults.ok()) << mimo_faults.status();
  EXPECT_DOUBLE_EQ((*arm_faults)->first_fault_time(), 5.0);
  EXPECT_DOUBLE_EQ((*mimo_faults)->first_fault_time(), 3.0);
}

// The physics tests run the Table I arm (tests/scenes/planar_arm3_model.h): it is this preset's.
TEST(PresetsTest, PaperArm3IsTheTableIArmOfThePhysicsTests) {
  const scenes::ArmSpec arm = PresetOrDie("paper-arm3").scene.arm;
  const scenes::ArmSpec table_i = scenes::testing::TableIArm();
  ASSERT_EQ(arm.links.size(), table_i.links.size());
  for (std::size_t i = 0; i < arm.links.size(); ++i) {
    EXPECT_EQ(arm.links[i].mass, table_i.links[i].mass) << i;
    EXPECT_EQ(arm.links[i].length, table_i.links[i].length) << i;
    EXPECT_EQ(arm.links[i].com_offset, table_i.links[i].com_offset) << i;
    EXPECT_EQ(arm.links[i].inertia_diag, table_i.links[i].inertia_diag) << i;
    EXPECT_EQ(arm.links[i].joint_axis, table_i.links[i].joint_axis) << i;
  }
  EXPECT_EQ(arm.base_position, table_i.base_position);
  EXPECT_EQ(arm.base_orientation, table_i.base_orientation);
  EXPECT_EQ(arm.gravity, table_i.gravity);
  EXPECT_TRUE(arm.urdf.empty());
  EXPECT_TRUE(arm.model.empty());
  EXPECT_EQ(arm.saturate_at_effort_limits, table_i.saturate_at_effort_limits);
}

TEST(PresetsTest, EveryPresetBuildsItsPlantFaultsAndReference) {
  for (const Scenario& s : Presets()) {
    SCOPED_TRACE(s.name);
    absl::StatusOr<int> m = scenes::SceneDof(s.scene);
    ASSERT_TRUE(m.ok()) << m.status();
    absl::StatusOr<std::unique_ptr<Plant>> plant = scenes::CreatePlant(s.scene);
    ASSERT_TRUE(plant.ok()) << plant.status();
    EXPECT_EQ((*plant)->dof(), *m);
    EXPECT_TRUE((*plant)->q().isApprox(s.scene.q0));
    EXPECT_TRUE(FaultModel::Create(s.faults, *m).ok());
    EXPECT_TRUE(Reference::Create(s.reference, *m).ok());
  }
}

}  // namespace
}  // namespace armbench::scenarios
