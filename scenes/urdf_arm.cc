#include "scenes/urdf_arm.h"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <exception>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "scenes/bullet_arm.h"
#include "scenes/model_catalogue.h"

namespace armbench::scenes {
namespace {

using absl::InvalidArgumentError;
using absl::StrCat;

// urdfdom reports why it refused a model through console_bridge, a process-wide sink: collect
// those messages while one parse runs (parses are serialised; they are short and bounded by
// kMaxUrdfBytes).
class CollectingHandler final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) messages.push_back(text);
  }
  std::vector<std::string> messages;
};

std::mutex& ParseMutex() {
  static std::mutex mutex;
  return mutex;
}

struct Pose {
  Eigen::Matrix3d rotation{Eigen::Matrix3d::Identity()};
  Eigen::Vector3d translation{Eigen::Vector3d::Zero()};
  Pose operator*(const Pose& other) const {
    return Pose{rotation * other.rotation, rotation * other.translation + translation};
  }
};

Pose ToPose(const urdf::Pose& p) {
  const Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  return Pose{q.normalized().toRotationMatrix(),
              Eigen::Vector3d(p.position.x, p.position.y, p.position.z)};
}

std::string LinkName(const std::string& name) { return StrCat("urdf: link \"", name, "\""); }
std::string JointName(const std::string& name) { return StrCat("urdf: joint \"", name, "\""); }

// One link's mass, COM and inertia about the COM, all in the frame of the body it is part of.
struct MassProperties {
  double mass{0.0};
  Eigen::Vector3d com{Eigen::Vector3d::Zero()};
  Eigen::Matrix3d inertia{Eigen::Matrix3d::Zero()};
};

// The link's <inertial> checked (mass > 0; inertia symmetric positive definite with principal
// moments obeying the triangle inequality, as every rigid body's do) and placed by `frame` (the
// link frame in the body frame).
absl::StatusOr<MassProperties> Inertial(const urdf::Link& link, const Pose& frame) {
  const urdf::Inertial& in = *link.inertial;
  const std::string where = LinkName(link.name);
  if (!std::isfinite(in.mass) || in.mass <= 0.0) {
    return InvalidArgumentError(StrCat(where, " <inertial><mass value>: must be > 0, got ", in.mass));
  }
  Eigen::Matrix3d inertia;
  inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (!inertia.allFinite()) {
    return InvalidArgumentError(StrCat(where, " <inertial><inertia>: must be finite"));
  }
  const Eigen::Vector3d moments = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(
                                      inertia, Eigen::EigenvaluesOnly)
                                      .eigenvalues();  // ascending
  if (!(moments[0] > 0.0)) {
    return InvalidArgumentError(StrCat(
        where, " <inertial><inertia>: must be positive definite, got principal moments (",
        moments[0], ", ", moments[1], ", ", moments[2], ") kg·m²"));
  }
  // The largest moment may not exceed the sum of the other two (equality: a flat plate); the
  // slack is rounding in the eigenvalues.
  if (moments[0] + moments[1] < moments[2] * (1.0 - 1e-12)) {
    return InvalidArgumentError(StrCat(
        where, " <inertial><inertia>: principal moments (", moments[0], ", ", moments[1], ", ",
        moments[2], ") kg·m² break the triangle inequality I1 + I2 >= I3"));
  }
  const Pose inertial = frame * ToPose(in.origin);
  return MassProperties{in.mass, inertial.translation,
                        inertial.rotation * inertia * inertial.rotation.transpose()};
}

// Σ of rigid parts about their common COM (parallel-axis theorem).
MassProperties Combine(const std::vector<MassProperties>& parts) {
  MassProperties out;
  for (const MassProperties& p : parts) {
    out.mass += p.mass;
    out.com += p.mass * p.com;
  }
  out.com /= out.mass;
  for (const MassProperties& p : parts) {
    const Eigen::Vector3d d = p.com - out.com;
    out.inertia += p.inertia + p.mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() -
                                         d * d.transpose());
  }
  return out;
}

absl::StatusOr<urdf::ModelInterfaceSharedPtr> Parse(const std::string& text) {
  // urdfdom drops TinyXML's position of a syntax error: parse once here to report it.
  {
    TiXmlDocument document;
    document.Parse(text.c_str());
    if (document.Error()) {
      return InvalidArgumentError(StrCat("urdf: malformed XML at line ", document.ErrorRow(),
                                         ", column ", document.ErrorCol(), ": ",
                                         document.ErrorDesc()));
    }
  }
  std::lock_guard<std::mutex> lock(ParseMutex());
  CollectingHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr model;
  std::string exception;
  try {
    model = urdf::parseURDF(text);
  } catch (const std::exception& e) {
    exception = e.what();
  }
  console_bridge::restorePreviousOutputHandler();
  if (model == nullptr) {
    if (!exception.empty()) handler.messages.push_back(exception);
    if (handler.messages.empty()) handler.messages.push_back("not a valid URDF model");
    return InvalidArgumentError(StrCat("urdf: ", absl::StrJoin(handler.messages, "; ")));
  }
  return model;
}

}  // namespace

absl::StatusOr<Chain> ChainFromUrdf(std::string_view urdf_text) {
  if (urdf_text.size() > kMaxUrdfBytes) {
    return absl::ResourceExhaustedError(StrCat("urdf: must be <= ", kMaxUrdfBytes,
                                               " bytes (server limit), got ", urdf_text.size()));
  }
  auto parsed = Parse(std::string(urdf_text));
  if (!parsed.ok()) return parsed.status();
  const urdf::ModelInterface& model = **parsed;
  if (model.joints_.size() > static_cast<std::size_t>(kMaxUrdfJoints)) {
    return InvalidArgumentError(StrCat("urdf: ", model.joints_.size(), " <joint> elements, at most ",
                                       kMaxUrdfJoints));
  }
  urdf::LinkConstSharedPtr link = model.getRoot();
  if (link == nullptr) return InvalidArgumentError("urdf: no root link");

  Chain chain;
  // Walk from the root: `frame` is the current URDF link's frame in the current body's frame
  // (the last moving link's, or the base's while `on_base`); fixed joints only extend it.
  Pose frame;
  bool on_base = true;
  std::vector<MassProperties> parts;  // of the current moving body
  auto close_body = [&]() {
    if (on_base) return;
    const MassProperties total = Combine(parts);
    ChainLink& body = chain.links.back();
    body.mass = total.mass;
    body.com = total.com;
    body.inertia = 0.5 * (total.inertia + total.inertia.transpose());
  };
  while (true) {
    if (link->child_joints.size() > 1) {
      std::vector<std::string> names;
      for (const auto& j : link->child_joints) names.push_back(StrCat("\"", j->name, "\""));
      return InvalidArgumentError(StrCat(LinkName(link->name), " has ", link->child_joints.size(),
                                         " child joints (", absl::StrJoin(names, ", "),
                                         "): only serial chains are supported"));
    }
    if (link->child_joints.empty()) break;
    const urdf::Joint& joint = *link->child_joints.front();
    const urdf::LinkConstSharedPtr child = model.getLink(joint.child_link_name);
    if (child == nullptr) {
      return InvalidArgumentError(
          StrCat(JointName(joint.name), ": child link \"", joint.child_link_name, "\" not found"));
    }
    if (joint.mimic != nullptr) {
      return InvalidArgumentError(StrCat(JointName(joint.name), " <mimic>: not supported"));
    }
    const Pose origin = ToPose(joint.parent_to_joint_origin_transform);
    switch (joint.type) {
      case urdf::Joint::FIXED: {
        frame = frame * origin;
        if (!on_base && child->inertial != nullptr) {
          auto part = Inertial(*child, frame);
          if (!part.ok()) return part.status();
          parts.push_back(*part);
        }
        break;
      }
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
      case urdf::Joint::PRISMATIC: {
        close_body();
        ChainLink body;
        body.joint_name = joint.name;
        body.link_name = child->name;
        body.type = joint.type == urdf::Joint::PRISMATIC ? JointType::kPrismatic
                                                         : JointType::kRevolute;
        const Pose placed = frame * origin;
        body.origin_rotation = placed.rotation;
        body.origin_translation = placed.translation;
        const Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
        if (!axis.allFinite() || !(axis.norm() > 1e-12)) {
          return InvalidArgumentError(
              StrCat(JointName(joint.name), " <axis xyz>: must be a nonzero vector"));
        }
        body.axis = axis.normalized();
        if (joint.dynamics != nullptr) {
          for (const auto& [value, name] : {std::pair{joint.dynamics->damping, "damping"},
                                            std::pair{joint.dynamics->friction, "friction"}}) {
            if (!std::isfinite(value) || value < 0.0) {
              return InvalidArgumentError(StrCat(JointName(joint.name), " <dynamics ", name,
                                                 ">: must be >= 0 and finite, got ", value));
            }
          }
          body.damping = joint.dynamics->damping;
          body.friction = joint.dynamics->friction;
        }
        if (joint.limits != nullptr) {
          const urdf::JointLimits& limit = *joint.limits;
          if (joint.type != urdf::Joint::CONTINUOUS) {
            if (!(limit.lower <= limit.upper)) {
              return InvalidArgumentError(StrCat(JointName(joint.name), " <limit>: lower ",
                                                 limit.lower, " must be <= upper ", limit.upper));
            }
            body.lower = limit.lower;
            body.upper = limit.upper;
          }
          // urdfdom reads an absent or zero effort/velocity as 0: no limit.
          if (limit.effort > 0.0) body.effort_limit = limit.effort;
          if (limit.velocity > 0.0) body.velocity_limit = limit.velocity;
        }
        if (child->inertial == nullptr) {
          return InvalidArgumentError(StrCat(LinkName(child->name),
                                             ": <inertial> with a <mass> > 0 is required for a "
                                             "link moved by joint \"",
                                             joint.name, "\""));
        }
        chain.links.push_back(std::move(body));
        on_base = false;
        frame = Pose{};
        parts.clear();
        auto part = Inertial(*child, frame);
        if (!part.ok()) return part.status();
        parts.push_back(*part);
        break;
      }
      case urdf::Joint::FLOATING:
      case urdf::Joint::PLANAR:
      default: {
        const char* type = joint.type == urdf::Joint::FLOATING ? "floating"
                           : joint.type == urdf::Joint::PLANAR ? "planar"
                                                               : "unknown";
        return InvalidArgumentError(StrCat(JointName(joint.name), " type=\"", type,
                                           "\": not supported (revolute, continuous, prismatic, "
                                           "fixed)"));
      }
    }
    link = child;
  }
  close_body();
  if (chain.links.empty()) {
    return InvalidArgumentError("urdf: no revolute, continuous or prismatic joint");
  }
  return chain;
}

absl::StatusOr<Chain> BuildChain(const ArmSpec& spec) {
  if (absl::Status s = Validate(spec); !s.ok()) return s;
  const bool described = !spec.urdf.empty() || !spec.model.empty();
  if (!spec.urdf.empty() && !spec.model.empty()) {
    return InvalidArgumentError("urdf: give either urdf or model, not both");
  }
  if (described && !spec.links.empty()) {
    return InvalidArgumentError(StrCat(spec.urdf.empty() ? "model" : "urdf",
                                       ": give either links or a URDF arm, not both"));
  }
  Chain chain;
  if (!spec.model.empty()) {
    const BundledModel* model = FindBundledModel(spec.model);
    if (model == nullptr) {
      return InvalidArgumentError(StrCat("model: unknown bundled model \"", spec.model,
                                         "\"; bundled: ", BundledModelNames()));
    }
    auto parsed = ChainFromUrdf(model->urdf);
    if (!parsed.ok()) {
      return absl::Status(parsed.status().code(),
                          StrCat("model: bundled \"", spec.model, "\": ", parsed.status().message()));
    }
    chain = *std::move(parsed);
  } else if (!spec.urdf.empty()) {
    auto parsed = ChainFromUrdf(spec.urdf);
    if (!parsed.ok()) return parsed.status();
    chain = *std::move(parsed);
  } else {
    return ChainFromLinks(spec);
  }
  chain.base_position = spec.base_position;
  const Eigen::Vector4d& o = spec.base_orientation;  // (x, y, z, w)
  chain.base_orientation = Eigen::Quaterniond(o[3], o[0], o[1], o[2]).normalized();
  chain.gravity = spec.gravity;
  return chain;
}

}  // namespace armbench::scenes
