#pragma once
// Plain data describing a scene, the faults on its actuators and the reference it tracks: what
// scenes/ builds its plants, fault models and references from. A scenario composes them with a
// law and the run options (scenarios/scenario.h). Field names are the proto's (armbench.v1), so a
// path reads the same on both sides.

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace armbench::scenes {

class ParsedUrdf;  // scenes/urdf_arm.h

inline constexpr double kForever = std::numeric_limits<double>::infinity();

/// One link of a serial chain of revolute joints. Link i's joint sits at the tip of link i−1
/// (at `length` along the parent's local +x; link 0's joint at the base); its COM lies at
/// `com_offset` along its own local +x.
struct LinkSpec {
  double mass{1.0};        ///< m_i > 0 [kg]
  double length{1.0};      ///< l_i ≥ 0 [m]
  double com_offset{0.5};  ///< l_ci [m], from the joint along the link
  Eigen::Vector3d inertia_diag{1.0, 1.0, 1.0};  ///< principal inertia about the COM [kg·m²], > 0
  Eigen::Vector3d joint_axis{0.0, 0.0, 1.0};    ///< unit joint axis in the link frame
};

struct ArmSpec {
  std::vector<LinkSpec> links;
  Eigen::Vector3d base_position{0.0, 0.0, 0.0};       ///< [m]
  Eigen::Vector4d base_orientation{0.0, 0.0, 0.0, 1.0};  ///< quaternion (x, y, z, w)
  Eigen::Vector3d gravity{0.0, -9.81, 0.0};           ///< [m/s²]
  /// URDF XML text (at most 1 MB; see urdf_arm.h); non-empty: the arm is this model and `links`
  /// must be empty.
  std::string urdf;
  /// A bundled model's name ("panda", "ur5"; model_catalogue.h); non-empty: the arm is its URDF.
  std::string model;
  /// URDF arms: |u_a,i| ≤ joint i's <limit effort> (faults.saturation_limits must then be empty).
  bool saturate_at_effort_limits{false};
  /// `urdf` parsed at most once, shared by the copies of this spec (urdf_arm.h ShareUrdfParse);
  /// null, or made for another text: BuildChain parses `urdf` itself.
  std::shared_ptr<const ParsedUrdf> parsed_urdf;
};

enum class SceneKind {
  kArm,        ///< a Bullet btMultiBody arm built from `arm`
  kPaperMimo2, ///< the analytic 2-D example (afs1) of Section IV
};

/// A plant event: from time t on, the last link carries this rigid payload (it replaces the one
/// an earlier event attached). The link and the payload move as one body: their masses add, the
/// centre of mass is the mass-weighted mean, the inertias add about it (parallel-axis theorem).
struct PayloadSpec {
  double t{0.0};      ///< [s] ≥ 0; applied before the first step at k·dt ≥ t
  double mass{1.0};   ///< m_p > 0 [kg]
  Eigen::Vector3d com{Eigen::Vector3d::Zero()};  ///< its centre of mass, last link's frame [m]
  /// Its inertia about its own centre of mass in the last link's axes [kg·m²], symmetric
  /// positive definite.
  Eigen::Matrix3d inertia{Eigen::Matrix3d::Zero()};
};

struct SceneSpec {
  SceneKind kind{SceneKind::kArm};
  ArmSpec arm{};                 ///< kArm only
  Eigen::VectorXd q0;            ///< q(0) / x1(0), dim m [rad]
  Eigen::VectorXd dq0;           ///< q̇(0) / x2(0), dim m [rad/s]; empty: zeros (at rest)
  std::vector<PayloadSpec> payloads;  ///< payload events in time order (arm scenes only)
};

/// ρ_i(t), ε_i(t) on [t_start, t_end). Outside every segment an actuator is healthy (ρ = 1, ε = 0).
struct FaultSegment {
  double t_start{0.0};       ///< [s]
  double t_end{kForever};    ///< [s], > t_start
  std::string rho{"1"};      ///< effectiveness ρ_i (muparser; t, q1.., dq1..)
  std::string epsilon{"0"};  ///< additive part ε_i [N·m]
};

/// The piecewise fault profile of one actuator.
struct ActuatorFaults {
  std::vector<FaultSegment> segments;  ///< in any order, not overlapping
};

/// The sensed signal a sensor fault acts on.
enum class SensedSignal {
  kQ,   ///< the joint position q_i
  kDq,  ///< the joint velocity q̇_i
};

/// One fault of the stages beyond the paper's (af) (scenes/fault_kinds.h: the kinds, their
/// parameters and bounds), active on [t_start, t_end) on one actuator or one joint's sensor.
struct StageFault {
  std::string kind;           ///< a row's name of FaultKinds() ("lock", "delay", "noise", …)
  int joint{1};               ///< the actuator or joint, 1-based (u1, q1), ≤ m
  SensedSignal signal{SensedSignal::kQ};  ///< sensor kinds only
  double t_start{0.0};        ///< [s] ≥ 0
  double t_end{kForever};     ///< [s], > t_start
  /// The kind's parameters in its row's order; NaN: unset (only for a parameter the row says
  /// is optional).
  std::vector<double> params;
};

/// u_a = sat(b·ρ(t)·u + ε(t)), plus the disturbance τ_d(q, q̇, t),          (af)
/// and the actuator and sensor stages around it (docs/faults.md gives the order).
struct FaultScenarioSpec {
  double polarity{1.0};                    ///< b ∈ {+1, −1}
  std::vector<ActuatorFaults> actuators;   ///< per actuator; empty: all healthy
  std::vector<std::string> disturbances;   ///< τ_d per joint; empty: none
  std::vector<double> saturation_limits;  ///< |u_a,i| ≤ limit_i [N·m], > 0; empty: none
  std::vector<StageFault> actuator_faults;  ///< lock, float, hard-over, delay, …; empty: none
  std::vector<StageFault> sensor_faults;    ///< bias, drift, noise, …; empty: none
};

/// q_d,i(t) = offset + amplitude·sin(omega·t + phase), with exact derivatives.
struct Sinusoid {
  double offset{0.0};     ///< [rad]
  double amplitude{0.0};  ///< [rad]
  double omega{1.0};      ///< [rad/s]
  double phase{0.0};      ///< [rad]
};

struct ReferenceSpec {
  enum class Kind { kSinusoid, kExpression };
  Kind kind{Kind::kSinusoid};
  std::vector<Sinusoid> sinusoids;    ///< kSinusoid: one per joint
  std::vector<std::string> positions;      ///< kExpression: q_d,i(t), one per joint
  std::vector<std::string> velocities;     ///< q̇_d,i(t), required with positions
  std::vector<std::string> accelerations;  ///< q̈_d,i(t), required with positions
};

}  // namespace armbench::scenes
