#include "scenes/urdf_arm.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "controllers/pd.h"
#include "scenes/arm_dynamics.h"
#include "scenes/bullet_arm.h"
#include "scenes/model_catalogue.h"
#include "scenes/plant_factory.h"

namespace armbench::scenes {
namespace urdf_arm_test {

using ::testing::HasSubstr;

// ---- URDF text builders -----------------------------------------------------------------------

std::string Robot(const std::string& body) {
  return absl::StrCat("<?xml version=\"1.0\"?>\n<robot name=\"test\">\n<link name=\"base\"/>\n",
                      body, "</robot>\n");
}

std::string Inertial(double mass, const std::string& xyz = "0 0 0", const std::string& rpy = "0 0 0",
                     const std::string& inertia =
                         "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"") {
  return absl::StrCat("<inertial><origin xyz=\"", xyz, "\" rpy=\"", rpy, "\"/><mass value=\"",
                      absl::StrFormat("%.17g", mass), "\"/><inertia ", inertia, "/></inertial>");
}

std::string Link(const std::string& name, const std::string& inertial) {
  return absl::StrCat("<link name=\"", name, "\">", inertial, "</link>\n");
}

std::string Joint(const std::string& name, const std::string& type, const std::string& parent,
                  const std::string& child, const std::string& xyz = "0 0 0",
                  const std::string& rpy = "0 0 0", const std::string& axis = "0 0 1",
                  const std::string& extra = "") {
  std::string limit = type == "revolute" || type == "prismatic"
                          ? "<limit lower=\"-3\" upper=\"3\" effort=\"50\" velocity=\"2\"/>"
                          : "";
  return absl::StrCat("<joint name=\"", name, "\" type=\"", type, "\"><origin xyz=\"", xyz,
                      "\" rpy=\"", rpy, "\"/><parent link=\"", parent, "\"/><child link=\"",
                      child, "\"/><axis xyz=\"", axis, "\"/>", limit, extra, "</joint>\n");
}

Chain Parse(const std::string& urdf) {
  auto chain = ChainFromUrdf(urdf);
  EXPECT_TRUE(chain.ok()) << chain.status();
  return chain.ok() ? *std::move(chain) : Chain{};
}

absl::Status ParseError(const std::string& urdf) { return ChainFromUrdf(urdf).status(); }

Chain Bundled(std::string_view name) {
  const BundledModel* model = FindBundledModel(name);
  EXPECT_NE(model, nullptr) << name;
  Chain chain = model ? Parse(std::string(model->urdf)) : Chain{};
  chain.gravity = Eigen::Vector3d(0, 0, -9.81);
  return chain;
}

std::unique_ptr<BulletArm> MakeArm(const Chain& chain) {
  auto arm = BulletArm::Create(chain);
  EXPECT_TRUE(arm.ok()) << arm.status();
  return std::move(arm).value();
}

Eigen::VectorXd RandomVector(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

// A 3-D chain with every feature: rotated joint frames, a prismatic joint, off-axis COMs,
// rotated inertial frames, a fixed joint merging a mass, joint damping.
std::string MixedChainUrdf(double damping) {
  const std::string dynamics = absl::StrCat("<dynamics damping=\"", damping, "\"/>");
  return Robot(
      Joint("j1", "revolute", "base", "l1", "0 0 0.3", "0.2 -0.1 0.4", "0 0 1", dynamics) +
      Link("l1", Inertial(2.0, "0.05 0.02 0.1", "0.3 0.2 -0.1",
                          "ixx=\"0.02\" ixy=\"0.001\" ixz=\"0\" iyy=\"0.03\" iyz=\"0\" izz=\"0.04\"")) +
      Joint("j2", "continuous", "l1", "l2", "0.1 0 0.2", "1.5707963267948966 0 0", "0 1 1") +
      Link("l2", Inertial(1.5, "0.2 0 0", "0 0 0",
                          "ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.05\" iyz=\"0\" izz=\"0.05\"")) +
      Joint("j2_fixed", "fixed", "l2", "l2_tool", "0.4 0 0", "0 0.5 0") +
      Link("l2_tool", Inertial(0.5, "0.05 0 0")) +
      Joint("j3", "prismatic", "l2_tool", "l3", "0.1 0.05 0", "0 0 0.3", "1 0 0") +
      Link("l3", Inertial(0.8, "0 0.03 0", "0.1 0.2 0.3",
                          "ixx=\"0.004\" ixy=\"0\" ixz=\"0\" iyy=\"0.005\" iyz=\"0\" izz=\"0.006\"")) +
      Joint("j4", "revolute", "l3", "l4", "0 0 0.15", "0 -0.7 0", "1 0 0", dynamics) +
      Link("l4", Inertial(0.6, "0 0 0.1", "0 0 0",
                          "ixx=\"0.003\" ixy=\"0\" ixz=\"0\" iyy=\"0.003\" iyz=\"0\" izz=\"0.001\"")));
}

// ---- Loading ----------------------------------------------------------------------------------

TEST(UrdfArmTest, PandaHasFrankasJointsLimitsAndGazMasses) {
  const Chain panda = Bundled("panda");
  ASSERT_EQ(panda.links.size(), 7u);
  const double effort[7] = {87, 87, 87, 87, 12, 12, 12};
  const double mass[7] = {4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522};
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(panda.links[i].joint_name, absl::StrCat("panda_joint", i + 1));
    EXPECT_EQ(panda.links[i].effort_limit, effort[i]);
    EXPECT_EQ(panda.links[i].type, JointType::kRevolute);
    // The massless flange (a fixed joint) leaves link 7's mass as identified.
    EXPECT_DOUBLE_EQ(panda.links[i].mass, mass[i]);
  }
  EXPECT_EQ(panda.links[3].lower, -3.0718);
  EXPECT_EQ(panda.links[3].upper, -0.0698);
  EXPECT_EQ(panda.links[4].velocity_limit, 2.61);
  // Joint 3's origin: (a, −d sin α, d cos α) = (0, −0.316, 0) with α = π/2 (Franka's MDH).
  EXPECT_NEAR((panda.links[2].origin_translation - Eigen::Vector3d(0, -0.316, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR((panda.links[2].origin_rotation * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(0, -1, 0))
                  .norm(),
              0, 1e-15);
}

TEST(UrdfArmTest, Ur5InertialsSitAtTheDhFramesCentreOfMass) {
  const Chain ur5 = Bundled("ur5");
  ASSERT_EQ(ur5.links.size(), 6u);
  // Link 2's COM (0.2125, 0, 0.11336) in DH frame 2, which is (a2, 0, d2) = (−0.425, 0, 0) in
  // the link frame with no rotation.
  EXPECT_NEAR((ur5.links[1].com - Eigen::Vector3d(-0.2125, 0, 0.11336)).norm(), 0, 1e-12);
  EXPECT_DOUBLE_EQ(ur5.links[5].effort_limit, 28.0);
  // The shoulder's cylinder axis is DH y1 = link z: Izz = m r²/2 in the link frame.
  EXPECT_NEAR(ur5.links[0].inertia(2, 2), 0.5 * 3.7 * 0.06 * 0.06, 1e-12);
}

TEST(UrdfArmTest, FixedJointMergesMassComAndInertiaIntoTheMovingParent) {
  // Two point-like masses on one body: 1 kg at x = 0.5 and, through a fixed joint at x = 1,
  // 2 kg at x = 1 + 0.2. Total 3 kg at x = (0.5 + 2·1.2)/3; Izz = Σ(Izz_k + m_k d_k²).
  const std::string urdf =
      Robot(Joint("j", "revolute", "base", "a") + Link("a", Inertial(1.0, "0.5 0 0")) +
            Joint("f", "fixed", "a", "b", "1 0 0") + Link("b", Inertial(2.0, "0.2 0 0")));
  const Chain chain = Parse(urdf);
  ASSERT_EQ(chain.links.size(), 1u);
  const double com = (0.5 * 1.0 + 1.2 * 2.0) / 3.0;
  EXPECT_DOUBLE_EQ(chain.links[0].mass, 3.0);
  EXPECT_NEAR(chain.links[0].com.x(), com, 1e-15);
  const double izz = 0.1 + 1.0 * std::pow(0.5 - com, 2) + 0.1 + 2.0 * std::pow(1.2 - com, 2);
  EXPECT_NEAR(chain.links[0].inertia(2, 2), izz, 1e-14);
  EXPECT_NEAR(chain.links[0].inertia(0, 0), 0.2, 1e-15);  // no lever arm about x
}

TEST(UrdfArmTest, ContinuousJointHasNoPositionLimitsAndAbsentDynamicsNoLosses) {
  const Chain chain =
      Parse(Robot(Joint("j", "continuous", "base", "a") + Link("a", Inertial(1.0))));
  ASSERT_EQ(chain.links.size(), 1u);
  EXPECT_TRUE(std::isinf(chain.links[0].lower) && std::isinf(chain.links[0].upper));
  EXPECT_TRUE(std::isinf(chain.links[0].effort_limit));
  EXPECT_EQ(chain.links[0].damping, 0.0);
  EXPECT_EQ(chain.links[0].friction, 0.0);
}

TEST(UrdfArmTest, PrismaticJointFallsFreelyUnderGravity) {
  // A vertical slider: q̈ = τ/m − g exactly, whatever the offsets.
  Chain chain = Parse(Robot(Joint("j", "prismatic", "base", "a", "0.3 0.1 0", "0 0 0", "0 0 1") +
                            Link("a", Inertial(2.0, "0.1 0.2 0.3"))));
  chain.gravity = Eigen::Vector3d(0, 0, -9.81);
  auto arm = MakeArm(chain);
  arm->Reset(Eigen::VectorXd::Constant(1, 0.4), Eigen::VectorXd::Constant(1, 0.7));
  EXPECT_NEAR(arm->Acceleration(Eigen::VectorXd::Constant(1, 5.0))[0], 5.0 / 2.0 - 9.81, 1e-12);
  Eigen::VectorXd tau(1);
  const ArmDynamics model(chain);
  model.InverseDynamics(*model.MakeData(), Eigen::VectorXd::Constant(1, 0.4),
                        Eigen::VectorXd::Constant(1, 0.7), Eigen::VectorXd::Constant(1, 1.0), tau);
  EXPECT_NEAR(tau[0], 2.0 * (1.0 + 9.81), 1e-12);
}

// Units follow the joints: a slider's q is in m and its u in N; an arm with both kinds says
// so, each joint's unit the one of its kind (what the files and figures print).
TEST(UrdfArmTest, UnitsAreThoseOfTheJointKinds) {
  auto slider = MakeArm(Parse(Robot(Joint("j", "prismatic", "base", "a", "0 0 0", "0 0 0",
                                          "0 0 1") +
                                    Link("a", Inertial(2.0, "0 0 0")))));
  EXPECT_EQ(slider->units().position, "m");
  EXPECT_EQ(slider->units().input, "N");
  auto mixed = MakeArm(Parse(MixedChainUrdf(0.0)));
  EXPECT_EQ(mixed->units().position, "(rad|m)");
  EXPECT_EQ(mixed->units().input, "(N·m|N)");
  auto panda = MakeArm(Bundled("panda"));
  EXPECT_EQ(panda->units().position, "rad");
  EXPECT_EQ(panda->units().input, "N·m");
}

TEST(UrdfArmTest, DynamicsDampingAndFrictionAreJointLosses) {
  // A rotor about the vertical: no gravity torque, I = Izz + m r² about the joint; the joint
  // feels −d q̇ − f sgn(q̇): q̈ = (τ − d q̇ − f sgn q̇)/I.
  const std::string urdf =
      Robot(Joint("j", "continuous", "base", "a", "0 0 0", "0 0 0", "0 0 1",
                  "<dynamics damping=\"0.3\" friction=\"0.2\"/>") +
            Link("a", Inertial(2.0, "0.5 0 0")));
  Chain chain = Parse(urdf);
  EXPECT_EQ(chain.links[0].damping, 0.3);
  EXPECT_EQ(chain.links[0].friction, 0.2);
  chain.gravity = Eigen::Vector3d(0, 0, -9.81);
  auto arm = MakeArm(chain);
  const double inertia = 0.1 + 2.0 * 0.25;
  for (double v : {1.5, -1.5}) {
    arm->Reset(Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, v));
    const double expected = (1.0 - 0.3 * v - 0.2 * (v > 0 ? 1 : -1)) / inertia;
    EXPECT_NEAR(arm->Acceleration(Eigen::VectorXd::Constant(1, 1.0))[0], expected, 1e-12) << v;
  }
  // One step of the plant sees the same losses.
  arm->Reset(Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, 1.5));
  arm->Step(0.0, 1e-3, Eigen::VectorXd::Constant(1, 1.0), nullptr);
  EXPECT_NEAR(arm->dq()[0], 1.5 + 1e-3 * (1.0 - 0.45 - 0.2) / inertia, 1e-12);
}

TEST(UrdfArmTest, CreatePlantBuildsABundledModelAndPrefixesErrors) {
  SceneSpec scene;
  scene.arm.links.clear();
  scene.arm.model = "ur5";
  scene.q0 = Eigen::VectorXd::Zero(6);
  scene.dq0 = Eigen::VectorXd::Zero(6);
  auto dof = SceneDof(scene);
  ASSERT_TRUE(dof.ok()) << dof.status();
  EXPECT_EQ(*dof, 6);
  EXPECT_TRUE(CreatePlant(scene).ok());

  scene.arm.model.clear();
  scene.arm.urdf = "<robot name=\"x\"><link name=\"a\">";
  const absl::Status bad = CreatePlant(scene).status();
  EXPECT_EQ(bad.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.message()), HasSubstr("scene.arm.urdf: malformed XML"));

  scene.arm.urdf.clear();
  scene.arm.model = "kuka";
  EXPECT_THAT(std::string(SceneDof(scene).status().message()),
              HasSubstr("scene.arm.model: unknown bundled model \"kuka\"; bundled: panda, ur5"));
}

TEST(UrdfArmTest, EffortLimitsBecomeTheSaturationOnlyWhenAsked) {
  SceneSpec scene;
  scene.arm.links.clear();
  scene.arm.model = "panda";
  FaultScenarioSpec faults;
  ASSERT_TRUE(ApplyEffortLimits(scene, &faults).ok());
  EXPECT_TRUE(faults.saturation_limits.empty());
  scene.arm.saturate_at_effort_limits = true;
  ASSERT_TRUE(ApplyEffortLimits(scene, &faults).ok());
  EXPECT_EQ(faults.saturation_limits, (std::vector<double>{87, 87, 87, 87, 12, 12, 12}));
  EXPECT_THAT(std::string(ApplyEffortLimits(scene, &faults).message()),
              HasSubstr("must be false when faults.saturation_limits is given"));
}

// ---- Bad models: one test per class ----------------------------------------------------------

TEST(UrdfArmErrorTest, MalformedXmlNamesItsLine) {
  const std::string urdf = "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n<link name=\"a\">\n"
                           "<inertial><mass value=\"1\"/></inertial\n</link>\n</robot>\n";
  const absl::Status s = ParseError(urdf);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("urdf: malformed XML at line "));
  EXPECT_THAT(std::string(s.message()), ::testing::ContainsRegex("line [45],"));
}

TEST(UrdfArmErrorTest, BranchingTreeNamesTheLinkWithTwoChildren) {
  const std::string urdf = Robot(Joint("j1", "revolute", "base", "a") + Link("a", Inertial(1)) +
                                 Joint("j2", "revolute", "a", "b") + Link("b", Inertial(1)) +
                                 Joint("j3", "revolute", "a", "c") + Link("c", Inertial(1)));
  const absl::Status s = ParseError(urdf);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()),
              HasSubstr("urdf: link \"a\" has 2 child joints (\"j2\", \"j3\")"));
}

TEST(UrdfArmErrorTest, MissingZeroOrNegativeMassNamesTheLink) {
  const absl::Status missing =
      ParseError(Robot(Joint("j", "revolute", "base", "arm") + "<link name=\"arm\"/>\n"));
  EXPECT_EQ(missing.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(missing.message()), HasSubstr("urdf: link \"arm\": <inertial>"));
  for (double mass : {0.0, -1.0}) {
    const absl::Status s =
        ParseError(Robot(Joint("j", "revolute", "base", "arm") + Link("arm", Inertial(mass))));
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(s.message()),
                HasSubstr(absl::StrCat("urdf: link \"arm\" <inertial><mass value>: must be > 0, got ",
                                       mass)));
  }
  // A fixed child with a bad mass is refused too.
  const absl::Status fixed = ParseError(
      Robot(Joint("j", "revolute", "base", "arm") + Link("arm", Inertial(1)) +
            Joint("f", "fixed", "arm", "tool") + Link("tool", Inertial(-2))));
  EXPECT_THAT(std::string(fixed.message()), HasSubstr("link \"tool\" <inertial><mass value>"));
}

TEST(UrdfArmErrorTest, InertiaNotPositiveDefiniteOrBreakingTheTriangleInequality) {
  const absl::Status indefinite = ParseError(
      Robot(Joint("j", "revolute", "base", "arm") +
            Link("arm", Inertial(1, "0 0 0", "0 0 0",
                                 "ixx=\"0.1\" ixy=\"0.2\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" "
                                 "izz=\"0.1\""))));
  EXPECT_EQ(indefinite.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(indefinite.message()),
              HasSubstr("urdf: link \"arm\" <inertial><inertia>: must be positive definite"));
  const absl::Status triangle = ParseError(
      Robot(Joint("j", "revolute", "base", "arm") +
            Link("arm", Inertial(1, "0 0 0", "0 0 0",
                                 "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" "
                                 "izz=\"0.5\""))));
  EXPECT_EQ(triangle.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(triangle.message()),
              HasSubstr("urdf: link \"arm\" <inertial><inertia>: principal moments (0.1, 0.1, "
                        "0.5) kg·m² break the triangle inequality"));
}

TEST(UrdfArmErrorTest, FloatingAndPlanarJointsAreRefused) {
  for (const std::string type : {"floating", "planar"}) {
    const absl::Status s =
        ParseError(Robot(Joint("free", type, "base", "arm") + Link("arm", Inertial(1))));
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << type;
    EXPECT_THAT(std::string(s.message()),
                HasSubstr(absl::StrCat("urdf: joint \"free\" type=\"", type, "\": not supported")));
  }
}

TEST(UrdfArmErrorTest, MoreThan64JointsAreRefused) {
  std::string body;
  std::string parent = "base";
  for (int i = 0; i < kMaxUrdfJoints + 1; ++i) {
    const std::string child = absl::StrCat("l", i);
    body += Joint(absl::StrCat("j", i), "revolute", parent, child, "0.1 0 0") +
            Link(child, Inertial(1));
    parent = child;
  }
  const absl::Status s = ParseError(Robot(body));
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("urdf: 65 <joint> elements, at most 64"));
}

TEST(UrdfArmErrorTest, UrdfOverOneMegabyteIsResourceExhaustedBeforeParsing) {
  // Not even XML: the size is checked first.
  const std::string huge(kMaxUrdfBytes + 1, '<');
  const absl::Status s = ParseError(huge);
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(s.message()),
              HasSubstr("urdf: must be <= 1048576 bytes (server limit), got 1048577"));
}

// Joints a→b, b→c, c→b would make the walk from the root grow the chain without end (memory
// without bound). Every loop is refused before urdfdom links it, naming the link reached
// again; so is one whose names are written with character references (read as decoded).
TEST(UrdfArmErrorTest, AKinematicLoopIsRefusedNamingTheLinkReachedTwice) {
  const std::string rooted =
      Robot(Joint("ab", "revolute", "base", "b") + Link("b", Inertial(1)) +
            Joint("bc", "revolute", "b", "c") + Link("c", Inertial(1)) +
            Joint("cb", "revolute", "c", "b"));
  const absl::Status s = ParseError(rooted);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(std::string(s.message()), "urdf: kinematic loop through link \"b\"");
  // Without a root (urdfdom would refuse it, leaking the loop), and a joint onto itself.
  EXPECT_EQ(std::string(ParseError(Robot(Link("b", Inertial(1)) + Link("c", Inertial(1)) +
                                         Joint("bc", "fixed", "b", "c") +
                                         Joint("cb", "fixed", "c", "b")))
                            .message()),
            "urdf: kinematic loop through link \"b\"");
  EXPECT_EQ(std::string(ParseError(Robot(Joint("j", "revolute", "base", "a") +
                                         Link("a", Inertial(1)) + Joint("aa", "fixed", "a", "a")))
                            .message()),
            "urdf: kinematic loop through link \"a\"");
  const std::string referenced =
      Robot(Joint("ab", "revolute", "base", "b") + Link("b", Inertial(1)) +
            Joint("bc", "revolute", "b", "c") + Link("c", Inertial(1)) +
            Joint("cb", "revolute", "c", "&#98;"));
  EXPECT_EQ(std::string(ParseError(referenced).message()),
            "urdf: kinematic loop through link \"b\"");
  // A link that is two joints' child without a loop is urdfdom's to refuse, as before.
  const absl::Status two_parents =
      ParseError(Robot(Joint("j1", "revolute", "base", "a") + Link("a", Inertial(1)) +
                       Link("x", Inertial(1)) + Joint("j2", "revolute", "x", "a")));
  EXPECT_EQ(two_parents.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(two_parents.message()), ::testing::Not(HasSubstr("loop")));
}

// urdfdom reads an <inertial> it cannot parse as 0 (it logs the failure and keeps the link), so a
// mass of abc, nan or inf would say "must be > 0, got 0". The message says what the text holds,
// for each part urdfdom drops that way.
TEST(UrdfArmErrorTest, AnUnreadableInertialValueSaysWhatItGot) {
  const auto with_inertial = [](const std::string& inertial) {
    return ParseError(Robot(Joint("j", "revolute", "base", "arm") + Link("arm", inertial)));
  };
  const std::string unit =
      "<inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/>";
  const std::string where = "urdf: link \"arm\" <inertial>";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"abc", "<mass value>: must be a number > 0, got abc"},
      {"nan", "<mass value>: must be finite, got nan"},
      {"inf", "<mass value>: must be finite, got inf"},
      {"-inf", "<mass value>: must be finite, got -inf"},
      {"1e999", "<mass value>: must be finite, got 1e999"},
      {"2 kg", "<mass value>: must be a number > 0, got \"2 kg\""},
      {"", "<mass value>: must be a number > 0, got \"\""},
  };
  for (const auto& [mass, message] : cases) {
    const absl::Status s =
        with_inertial("<inertial><mass value=\"" + mass + "\"/>" + unit + "</inertial>");
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << mass;
    EXPECT_EQ(std::string(s.message()), where + message) << mass;
  }
  EXPECT_EQ(std::string(with_inertial("<inertial>" + unit + "</inertial>").message()),
            where + "<mass value>: missing");
  EXPECT_EQ(std::string(with_inertial("<inertial><mass value=\"1\"/><inertia ixx=\"abc\" ixy=\"0\" "
                                      "ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial>")
                            .message()),
            where + "<inertia ixx>: must be a number, got abc");
  EXPECT_EQ(std::string(with_inertial("<inertial><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" "
                                      "ixz=\"0\" iyy=\"nan\" iyz=\"0\" izz=\"0.1\"/></inertial>")
                            .message()),
            where + "<inertia iyy>: must be finite, got nan");
  EXPECT_EQ(std::string(with_inertial("<inertial><mass value=\"1\"/></inertial>").message()),
            where + "<inertia>: missing");
  EXPECT_EQ(std::string(with_inertial("<inertial><origin xyz=\"nan 0 0\"/><mass value=\"1\"/>" +
                                      unit + "</inertial>")
                            .message()),
            where + "<origin xyz>: must be 3 numbers, got \"nan 0 0\"");
  EXPECT_EQ(std::string(with_inertial("<inertial><origin rpy=\"0 0\"/><mass value=\"1\"/>" + unit +
                                      "</inertial>")
                            .message()),
            where + "<origin rpy>: must be 3 numbers, got \"0 0\"");
  // A readable non-positive mass is shown as written.
  EXPECT_EQ(std::string(with_inertial("<inertial><mass value=\"-0.5e-3\"/>" + unit + "</inertial>")
                            .message()),
            where + "<mass value>: must be > 0, got -0.5e-3");
}

// The joints' numbers are urdfdom's to refuse (it refuses the model); its messages say what they
// got.
TEST(UrdfArmErrorTest, AnUnreadableJointValueIsRefusedSayingWhatItGot) {
  const auto refused = [](const std::string& joint) {
    return ParseError(Robot(joint + Link("arm", Inertial(1))));
  };
  const std::string ends = "<parent link=\"base\"/><child link=\"arm\"/>";
  for (const auto& [element, got] : std::vector<std::pair<std::string, std::string>>{
           {"<origin xyz=\"inf 0 0\"/>", "inf"},
           {"<axis xyz=\"nan 0 1\"/>", "nan"},
           {"<limit lower=\"abc\" upper=\"1\" effort=\"1\" velocity=\"1\"/>", "abc"},
           {"<limit lower=\"-1\" upper=\"1\" effort=\"nan\" velocity=\"1\"/>", "nan"},
           {"<dynamics damping=\"inf\"/>", "inf"},
           {"<dynamics friction=\"1e999\"/>", "1e999"},
       }) {
    const absl::Status s =
        refused("<joint name=\"j\" type=\"continuous\">" + ends + element + "</joint>\n");
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << element;
    EXPECT_THAT(std::string(s.message()), HasSubstr(got)) << element;
    EXPECT_THAT(std::string(s.message()), HasSubstr("joint")) << element;
  }
}

// Deep nesting and many attributes through ChainFromUrdf: refused by the pre-scan, before
// TinyXML.
TEST(UrdfArmErrorTest, AUrdfOverTheIntakeBoundsIsRefusedNamingTheBoundAndTheLine) {
  std::string nested = "<robot name=\"r\">";
  for (int i = 0; i < 40'000; ++i) nested += "<a>";
  for (int i = 0; i < 40'000; ++i) nested += "</a>";
  const absl::Status deep = ParseError(nested + "</robot>");
  EXPECT_EQ(deep.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(std::string(deep.message()), "urdf: line 1: elements nested deeper than 64 levels");
  std::string attributes = "<robot name=\"r\">\n<link name=\"a\"";
  for (int i = 0; i < 60'000; ++i) attributes += absl::StrCat(" a", i, "=\"\"");
  const absl::Status wide = ParseError(attributes + "/></robot>");
  EXPECT_EQ(wide.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(std::string(wide.message()), "urdf: line 2: an element with more than 32 attributes");
}

// One parse per request: copies of a spec share its ParsedUrdf, which parses on first use only; a
// copy whose text changed parses its own text.
TEST(UrdfArmTest, CopiesOfASpecShareOneParseOfItsUrdf) {
  ArmSpec spec;
  spec.links.clear();
  spec.urdf = Robot(Joint("j", "revolute", "base", "a") + Link("a", Inertial(2.0)));
  ShareUrdfParse(&spec);
  ASSERT_NE(spec.parsed_urdf, nullptr);
  const ArmSpec copy = spec;
  EXPECT_EQ(copy.parsed_urdf, spec.parsed_urdf);
  const std::shared_ptr<const ParsedUrdf> shared = spec.parsed_urdf;
  ShareUrdfParse(&spec);  // already has the parse of its text
  EXPECT_EQ(spec.parsed_urdf, shared);
  const absl::StatusOr<Chain>& first = shared->chain();
  EXPECT_EQ(&shared->chain(), &first);  // kept, not parsed again
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(BuildChain(copy)->links[0].mass, 2.0);
  ArmSpec changed = copy;
  changed.urdf = Robot(Joint("j", "revolute", "base", "a") + Link("a", Inertial(3.0)));
  EXPECT_FALSE(changed.parsed_urdf->Describes(changed.urdf));
  EXPECT_EQ(BuildChain(changed)->links[0].mass, 3.0);
  ShareUrdfParse(&changed);
  EXPECT_NE(changed.parsed_urdf, shared);
  EXPECT_EQ(changed.parsed_urdf->chain()->links[0].mass, 3.0);
}

// ---- Physics -----------------------------------------------------------------------------------

// Largest |E(t) − E(0)| over `duration` s of torque-free, lossless motion of the Panda.
double PandaEnergyDrift(double dt, double duration) {
  auto arm = MakeArm(Bundled("panda"));
  Eigen::VectorXd q0(7);
  q0 << 0.3, -0.6, 0.4, -2.0, 0.5, 1.6, 0.2;
  arm->Reset(q0, Eigen::VectorXd::Zero(7));
  const double e0 = arm->Energy();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(7);
  const long steps = std::lround(duration / dt);
  double drift = 0.0;
  for (long k = 0; k < steps; ++k) {
    arm->Step(static_cast<double>(k) * dt, dt, zero, nullptr);
    drift = std::max(drift, std::abs(arm->Energy() - e0));
  }
  return drift;
}

TEST(UrdfArmPhysicsTest, PandaConservesEnergyWithFirstOrderDriftInDt) {
  // Torque-free fall from a bent pose for 1 s (no limits, no contact): the light wrist whips up
  // to ~100 rad/s, the stiffest test of the step. E(0) ≈ 88 J (the zero of potential energy is
  // the base). Semi-implicit Euler: the energy error is O(dt).
  double previous = 0.0;
  for (double dt : {2e-4, 1e-4, 5e-5}) {
    const double drift = PandaEnergyDrift(dt, 1.0);
    std::printf("panda energy drift over 1 s at dt = %g s: %.3e J\n", dt, drift);
    EXPECT_LT(drift, 1.0) << dt;  // ≈ 1 % of E(0) at worst
    if (previous > 0.0) {
      EXPECT_GT(drift, 0.35 * previous) << dt;  // halving dt halves the drift (first order)
      EXPECT_LT(drift, 0.65 * previous) << dt;
    }
    previous = drift;
  }
}

TEST(UrdfArmPhysicsTest, MassMatrixIsSymmetricPositiveDefinite) {
  std::mt19937 rng(7);
  for (const char* name : {"panda", "ur5"}) {
    const Chain chain = Bundled(name);
    auto arm = MakeArm(chain);
    const int n = static_cast<int>(chain.links.size());
    for (int trial = 0; trial < 20; ++trial) {
      arm->Reset(RandomVector(rng, n, 2.5), Eigen::VectorXd::Zero(n));
      const Eigen::MatrixXd mass = arm->MassMatrix();
      EXPECT_LT((mass - mass.transpose()).cwiseAbs().maxCoeff(), 1e-12 * mass.norm()) << name;
      EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(mass).eigenvalues().minCoeff(), 0.0)
          << name;
    }
  }
}

// Bullet's M(q), h(q, q̇) and q̈ against the independent Newton–Euler recursion.
void ExpectBulletAgreesWithNewtonEuler(const Chain& chain, unsigned seed) {
  auto arm = MakeArm(chain);
  const ArmDynamics model(chain);
  const auto model_data = model.MakeData();
  const int n = static_cast<int>(chain.links.size());
  std::mt19937 rng(seed);
  double worst_mass = 0.0, worst_bias = 0.0, worst_acc = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomVector(rng, n, 2.5);
    const Eigen::VectorXd dq = RandomVector(rng, n, 2.0);
    const Eigen::VectorXd tau = RandomVector(rng, n, 10.0);
    arm->Reset(q, dq);
    const Eigen::MatrixXd mass = arm->MassMatrix();
    const Eigen::MatrixXd mass_ne = model.MassMatrix(q);
    worst_mass = std::max(worst_mass, (mass - mass_ne).cwiseAbs().maxCoeff() /
                                          mass_ne.cwiseAbs().maxCoeff());
    // h = τ − M q̈ from Bullet's forward dynamics, against Newton–Euler with q̈ = 0.
    const Eigen::VectorXd ddq = arm->Acceleration(tau);
    Eigen::VectorXd bias_ne(n), zero = Eigen::VectorXd::Zero(n), tau_ne(n);
    model.InverseDynamics(*model_data, q, dq, zero, bias_ne);
    const Eigen::VectorXd bias = tau - mass * ddq;
    worst_bias = std::max(worst_bias, (bias - bias_ne).cwiseAbs().maxCoeff() /
                                          std::max(1.0, bias_ne.cwiseAbs().maxCoeff()));
    // q̈ from Newton–Euler: M_ne q̈ = τ − h_ne.
    const Eigen::VectorXd ddq_ne = mass_ne.ldlt().solve(tau - bias_ne);
    worst_acc = std::max(worst_acc, (ddq - ddq_ne).cwiseAbs().maxCoeff() /
                                        std::max(1.0, ddq_ne.cwiseAbs().maxCoeff()));
  }
  std::printf("Bullet vs Newton-Euler (%zu joints): M %.2e, h %.2e, ddq %.2e (relative)\n",
              chain.links.size(), worst_mass, worst_bias, worst_acc);
  EXPECT_LT(worst_mass, 1e-9);
  EXPECT_LT(worst_bias, 1e-9);
  EXPECT_LT(worst_acc, 1e-9);
}

TEST(UrdfArmPhysicsTest, PandaBulletAgreesWithNewtonEuler) {
  ExpectBulletAgreesWithNewtonEuler(Bundled("panda"), 1);
}

TEST(UrdfArmPhysicsTest, Ur5BulletAgreesWithNewtonEuler) {
  ExpectBulletAgreesWithNewtonEuler(Bundled("ur5"), 2);
}

TEST(UrdfArmPhysicsTest, MixedChainWithPrismaticFixedAndDampingAgreesWithNewtonEuler) {
  Chain chain = Parse(MixedChainUrdf(0.4));
  ASSERT_EQ(chain.links.size(), 4u);
  chain.gravity = Eigen::Vector3d(0.3, -1.0, -9.81);
  chain.base_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  ExpectBulletAgreesWithNewtonEuler(chain, 3);
}

TEST(UrdfArmPhysicsTest, RotatedInertialFrameMovesLikeTheRotationFoldedIntoTheTensor) {
  // Link 1's inertial has rpy (0.3, −0.5, 1.1) and a diagonal tensor; the twin writes the same
  // tensor R·diag·Rᵀ in link axes with rpy 0 (R from Eigen, independently of urdfdom).
  const Eigen::Matrix3d rotation =
      (Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Matrix3d folded = rotation * Eigen::Vector3d(0.02, 0.05, 0.06).asDiagonal() *
                                 rotation.transpose();
  const auto tensor = [](const Eigen::Matrix3d& i) {
    return absl::StrFormat("ixx=\"%.17g\" ixy=\"%.17g\" ixz=\"%.17g\" iyy=\"%.17g\" iyz=\"%.17g\" izz=\"%.17g\"",
                           i(0, 0), i(0, 1), i(0, 2), i(1, 1), i(1, 2), i(2, 2));
  };
  const auto urdf = [&](const std::string& rpy, const Eigen::Matrix3d& inertia) {
    return Robot(Joint("j1", "revolute", "base", "a", "0 0 0", "0 0 0", "0 1 0") +
                 Link("a", Inertial(2.0, "0.3 0.1 -0.05", rpy, tensor(inertia))) +
                 Joint("j2", "revolute", "a", "b", "0.6 0 0", "0.4 0 0", "1 0 1") +
                 Link("b", Inertial(1.0, "0.2 0 0")));
  };
  Chain rotated = Parse(urdf("0.3 -0.5 1.1", Eigen::Vector3d(0.02, 0.05, 0.06).asDiagonal()));
  Chain twin = Parse(urdf("0 0 0", folded));
  for (Chain* c : {&rotated, &twin}) c->gravity = Eigen::Vector3d(0, 0, -9.81);
  auto a = MakeArm(rotated);
  auto b = MakeArm(twin);
  const Eigen::Vector2d q0(0.4, -0.3), dq0(1.0, 2.0);
  a->Reset(q0, dq0);
  b->Reset(q0, dq0);
  const double dt = 1e-3;
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * dt;
    const Eigen::Vector2d tau(2.0 * std::sin(3.0 * t), std::cos(t));
    a->Step(t, dt, tau, nullptr);
    b->Step(t, dt, tau, nullptr);
    worst = std::max(worst, (a->q() - b->q()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-9);
  // And the motion is not trivially the same as with the unrotated diagonal tensor.
  Chain unrotated = Parse(urdf("0 0 0", Eigen::Vector3d(0.02, 0.05, 0.06).asDiagonal()));
  unrotated.gravity = rotated.gravity;
  auto c = MakeArm(unrotated);
  c->Reset(q0, dq0);
  for (int k = 0; k < 2000; ++k) {
    const double t = k * dt;
    c->Step(t, dt, Eigen::Vector2d(2.0 * std::sin(3.0 * t), std::cos(t)), nullptr);
  }
  EXPECT_GT((c->q() - a->q()).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(UrdfArmPhysicsTest, ComputedTorqueTracksOnThePandaWithTheNominalModel) {
  auto arm = MakeArm(Bundled("panda"));
  auto law = controllers::ComputedTorque::Create({.kp = 400.0, .kd = 40.0}, arm->nominal_model());
  ASSERT_TRUE(law.ok()) << law.status();
  Eigen::VectorXd q0(7);
  q0 << 0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.5;
  arm->Reset(q0 + Eigen::VectorXd::Constant(7, 0.05), Eigen::VectorXd::Zero(7));
  const double dt = 1e-3;
  Eigen::VectorXd u(7), q_ref(7), dq_ref(7), ddq_ref(7);
  // Computed torque declares no signals of its own: an empty buffer of the width they need.
  ASSERT_EQ(controllers::StatesWidth((*law)->states(), 7), 0);
  std::vector<double> states;
  double final_error = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * dt;
    for (int i = 0; i < 7; ++i) {
      const double w = 1.0 + 0.1 * i;
      q_ref[i] = q0[i] + 0.3 * std::sin(w * t);
      dq_ref[i] = 0.3 * w * std::cos(w * t);
      ddq_ref[i] = -0.3 * w * w * std::sin(w * t);
    }
    (*law)->compute({t, arm->q(), arm->dq(), q_ref, dq_ref, ddq_ref}, dt, u, states);
    arm->Step(t, dt, u, nullptr);
    final_error = (arm->q() - q_ref).norm();
  }
  // Exact model: the error obeys ë + kd ė + kp e = 0 up to the O(dt) of the discrete loop.
  EXPECT_LT(final_error, 1e-3);
}

TEST(UrdfArm, ElementsReadPastAreNamedWithTheirCounts) {
  const std::string inertial = Inertial(2.0);
  const std::string geometry =
      "<geometry><mesh filename=\"package://arm/link1.stl\"/></geometry>";
  const std::string ros_urdf = Robot(absl::StrCat(
      "<link name=\"l1\">", inertial, "<visual>", geometry, "</visual><collision>", geometry,
      "</collision></link>\n", Joint("j1", "revolute", "base", "l1"),
      "<transmission name=\"t1\"><joint name=\"j1\"/></transmission>\n"
      "<gazebo reference=\"l1\"/>\n"));
  const Chain chain = Parse(ros_urdf);
  EXPECT_THAT(chain.ignored_elements,
              ::testing::ElementsAre("1 <visual>", "1 <collision>", "2 <mesh>",
                                     "1 <transmission>", "1 <gazebo>"));
  // Read past means no effect on the dynamics: the same chain as without them.
  const Chain bare = Parse(Robot(absl::StrCat(Link("l1", inertial),
                                              Joint("j1", "revolute", "base", "l1"))));
  EXPECT_TRUE(bare.ignored_elements.empty());
  ASSERT_EQ(chain.links.size(), bare.links.size());
  EXPECT_EQ(chain.links[0].mass, bare.links[0].mass);
  EXPECT_EQ(chain.links[0].inertia, bare.links[0].inertia);
}

}  // namespace urdf_arm_test
}  // namespace armbench::scenes
