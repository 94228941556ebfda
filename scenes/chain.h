#pragma once
// A serial chain of rigid links in general 3-D joint frames: the one arm description that the
// Bullet plant (bullet_arm) and the Newton–Euler model (arm_dynamics) are built from. The
// link-by-link ArmSpec (ChainFromLinks) and a URDF (urdf_arm) both become one of these.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <string>
#include <vector>

#include "scenes/specs.h"

namespace armbench::scenes {

enum class JointType {
  kRevolute,   ///< q [rad]: rotation about `axis`
  kPrismatic,  ///< q [m]: translation along `axis`
};

/// One moving link and the joint that carries it. Frames follow URDF: the link frame is the
/// joint frame, placed in the parent link's frame by (origin_translation, origin_rotation) at
/// q = 0; the joint then rotates or translates the link about/along `axis` (link frame).
struct ChainLink {
  std::string joint_name;  ///< for messages ("panda_joint3", "links[2]")
  std::string link_name;
  JointType type{JointType::kRevolute};
  Eigen::Vector3d origin_translation{Eigen::Vector3d::Zero()};  ///< in the parent frame [m]
  Eigen::Matrix3d origin_rotation{Eigen::Matrix3d::Identity()};  ///< link → parent at q = 0
  Eigen::Vector3d axis{Eigen::Vector3d::UnitZ()};  ///< unit, in the link frame
  double mass{1.0};                                ///< > 0 [kg]
  Eigen::Vector3d com{Eigen::Vector3d::Zero()};    ///< centre of mass in the link frame [m]
  /// Inertia about the COM in link-frame axes [kg·m²], symmetric positive definite.
  Eigen::Matrix3d inertia{Eigen::Matrix3d::Identity()};
  /// URDF <dynamics>: viscous damping [N·m·s/rad or N·s/m] and Coulomb friction [N·m or N]:
  /// the joint feels −damping·q̇ − friction·sgn(q̇) (0 when absent).
  double damping{0.0};
  double friction{0.0};
  /// URDF <limit>: position range (revolute/prismatic; ±∞ for continuous), |q̇| and |τ| bounds
  /// (∞ when absent). Reported, not enforced; the effort becomes a saturation only on request.
  double lower{-std::numeric_limits<double>::infinity()};
  double upper{std::numeric_limits<double>::infinity()};
  double velocity_limit{std::numeric_limits<double>::infinity()};
  double effort_limit{std::numeric_limits<double>::infinity()};
};

struct Chain {
  std::vector<ChainLink> links;  ///< from the base outwards; the joint count m is their number
  Eigen::Vector3d base_position{Eigen::Vector3d::Zero()};  ///< root frame in the world [m]
  Eigen::Quaterniond base_orientation{Eigen::Quaterniond::Identity()};  ///< root → world, unit
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};                           ///< world [m/s²]
  /// Of a URDF: the elements read past and not simulated, with their counts ("7 <visual>"), in
  /// kIgnoredUrdfElements' order (urdf_scan.h); empty when there were none.
  std::vector<std::string> ignored_elements;
};

/// The link-by-link spec as a chain: joint i at (length_{i−1}, 0, 0) of link i−1 with no
/// rotation, the COM at (com_offset, 0, 0), diagonal inertia, the axis normalised. The spec must
/// have passed Validate (bullet_arm.h).
Chain ChainFromLinks(const ArmSpec& spec);

}  // namespace armbench::scenes
