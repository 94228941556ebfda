#include "scenes/urdf_arm.h"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "absl/cleanup/cleanup.h"
#include "absl/status/status.h"
#include "absl/strings/escaping.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "base/check.h"
#include "scenes/bullet_arm.h"
#include "scenes/model_catalogue.h"
#include "scenes/urdf_scan.h"

namespace armbench::scenes {
namespace {

using absl::InvalidArgumentError;
using absl::StrCat;

// urdfdom reports why it refused a model through console_bridge, a process-wide sink: collect
// those messages while one parse runs (parses are serialised; they are short, bounded by the
// intake bounds), the first few only (a refusal quotes them; urdfdom logs one or two per element
// it cannot read).
class CollectingHandler final : public console_bridge::OutputHandler {
 public:
  static constexpr std::size_t kKept = 4;
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR) return;
    if (messages.size() < kKept) {
      messages.push_back(text);
    } else {
      ++dropped;
    }
  }
  std::vector<std::string> messages;
  std::size_t dropped{0};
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

// ---- The text as written, for messages ------------------------------------------------------

// The text's TinyXML document, parsed on first use: only once a check failed, to locate the
// malformed XML urdfdom refused (urdfdom drops TinyXML's position) or to show the attribute text
// behind a value urdfdom could not read (it leaves 0). The pre-scan bounded the text, so this
// second pass costs what urdfdom's did.
class WrittenText {
 public:
  explicit WrittenText(const std::string& text) : text_(text) {}
  const TiXmlDocument& Document() {
    if (document_ == nullptr) {
      document_ = std::make_unique<TiXmlDocument>();
      document_->Parse(text_.c_str());
    }
    return *document_;
  }
  /// The first <robot>'s first <link> named `name`, as urdfdom reads it; null if none.
  const TiXmlElement* Link(const std::string& name) {
    const TiXmlElement* robot = Document().FirstChildElement("robot");
    if (robot == nullptr) return nullptr;
    for (const TiXmlElement* link = robot->FirstChildElement("link"); link != nullptr;
         link = link->NextSiblingElement("link")) {
      if (const char* n = link->Attribute("name"); n != nullptr && name == n) return link;
    }
    return nullptr;
  }

 private:
  const std::string& text_;
  std::unique_ptr<TiXmlDocument> document_;
};

// An attribute's text in a message: as written when short and plain, quoted when it holds a
// space or is empty, escaped and cut at 64 bytes otherwise.
std::string Shown(std::string_view text) {
  constexpr std::size_t kShown = 64;
  std::string shown = absl::CHexEscape(absl::string_view(text.data(), std::min(text.size(), kShown)));
  if (text.size() > kShown) absl::StrAppend(&shown, "…");
  if (shown.empty() || shown.find(' ') != std::string::npos) shown = StrCat("\"", shown, "\"");
  return shown;
}

// Why urdfdom reads no number from `text` (urdf::strToDouble, what it parses with, throws): "must
// be finite, got nan" for what is a number to anyone but a std::istream (nan, inf, 1e999), "must
// be a number<bound>, got abc" otherwise; nullopt when urdfdom reads it.
std::optional<std::string> Unreadable(const char* text, std::string_view bound) {
  try {
    urdf::strToDouble(text);
    return std::nullopt;
  } catch (const std::runtime_error&) {
  }
  if (double v = 0; absl::SimpleAtod(text, &v) && !std::isfinite(v)) {
    return StrCat("must be finite, got ", Shown(text));
  }
  return StrCat("must be a number", base::ToAbsl(bound), ", got ", Shown(text));
}

// What of a link's <inertial> urdfdom dropped: it parses the origin, the mass and the inertia in
// that order and, at the first it cannot read, keeps the link with what it had (mass and inertia
// 0) and only logs it. OK when nothing was dropped.
absl::Status DroppedInertialPart(WrittenText& text, const std::string& link_name) {
  const TiXmlElement* link = text.Link(link_name);
  const TiXmlElement* inertial = link ? link->FirstChildElement("inertial") : nullptr;
  if (inertial == nullptr) return absl::OkStatus();
  const std::string where = StrCat(LinkName(link_name), " <inertial>");
  if (const TiXmlElement* origin = inertial->FirstChildElement("origin")) {
    for (const char* attribute : {"xyz", "rpy"}) {
      const char* written = origin->Attribute(attribute);
      if (written == nullptr) continue;
      try {
        urdf::Vector3().init(written);
      } catch (const urdf::ParseError&) {
        return InvalidArgumentError(StrCat(where, "<origin ", attribute,
                                           ">: must be 3 numbers, got ", Shown(written)));
      }
    }
  }
  const TiXmlElement* mass = inertial->FirstChildElement("mass");
  const char* mass_value = mass ? mass->Attribute("value") : nullptr;
  if (mass_value == nullptr) {
    return InvalidArgumentError(StrCat(where, "<mass value>: missing"));
  }
  if (auto why = Unreadable(mass_value, " > 0")) {
    return InvalidArgumentError(StrCat(where, "<mass value>: ", *why));
  }
  const TiXmlElement* inertia = inertial->FirstChildElement("inertia");
  if (inertia == nullptr) return InvalidArgumentError(StrCat(where, "<inertia>: missing"));
  for (const char* attribute : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}) {
    const char* written = inertia->Attribute(attribute);
    if (written == nullptr) {
      return InvalidArgumentError(StrCat(where, "<inertia ", attribute, ">: missing"));
    }
    if (auto why = Unreadable(written, "")) {
      return InvalidArgumentError(StrCat(where, "<inertia ", attribute, ">: ", *why));
    }
  }
  return absl::OkStatus();
}

// The link's <inertial> checked (mass > 0; inertia symmetric positive definite with principal
// moments obeying the triangle inequality, as every rigid body's do) and placed by `frame` (the
// link frame in the body frame). A failed check first looks for the part urdfdom dropped, the
// cause of a 0 it reports.
absl::StatusOr<MassProperties> Inertial(const urdf::Link& link, const Pose& frame,
                                        WrittenText& text) {
  const urdf::Inertial& in = *link.inertial;
  const std::string where = LinkName(link.name);
  const auto refuse = [&](std::string message) -> absl::Status {
    if (absl::Status dropped = DroppedInertialPart(text, link.name); !dropped.ok()) {
      return dropped;
    }
    return InvalidArgumentError(std::move(message));
  };
  if (!std::isfinite(in.mass) || in.mass <= 0.0) {
    const TiXmlElement* written = text.Link(link.name);
    const TiXmlElement* inertial = written ? written->FirstChildElement("inertial") : nullptr;
    const TiXmlElement* mass = inertial ? inertial->FirstChildElement("mass") : nullptr;
    const char* value = mass ? mass->Attribute("value") : nullptr;
    return refuse(StrCat(where, " <inertial><mass value>: must be > 0, got ",
                         value ? Shown(value) : base::Shortest(in.mass)));
  }
  Eigen::Matrix3d inertia;
  inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (!inertia.allFinite()) {
    return refuse(StrCat(where, " <inertial><inertia>: must be finite"));
  }
  const Eigen::Vector3d moments = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(
                                      inertia, Eigen::EigenvaluesOnly)
                                      .eigenvalues();  // ascending
  if (!(moments[0] > 0.0)) {
    return refuse(StrCat(
        where, " <inertial><inertia>: must be positive definite, got principal moments (",
        moments[0], ", ", moments[1], ", ", moments[2], ") kg·m²"));
  }
  // The largest moment may not exceed the sum of the other two (equality: a flat plate); the
  // slack is rounding in the eigenvalues.
  if (moments[0] + moments[1] < moments[2] * (1.0 - 1e-12)) {
    return refuse(StrCat(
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

// ---- Kinematic loops ---------------------------------------------------------------------------

// A link a kinematic loop passes through (the first reached again, walking from the roots, then
// from every link not yet walked), given each joint's (parent, child) link names; nullopt when
// the joints form a forest. Iterative: the number of joints is bounded by kMaxUrdfNodes only.
std::optional<std::string> LoopLink(const std::vector<std::pair<std::string, std::string>>& joints) {
  std::unordered_map<std::string_view, int> ids;
  std::vector<std::string_view> names;
  const auto id = [&](std::string_view name) {
    const auto [it, added] = ids.emplace(name, static_cast<int>(names.size()));
    if (added) names.push_back(name);
    return it->second;
  };
  std::vector<std::pair<int, int>> edges;
  for (const auto& [parent, child] : joints) {
    if (parent.empty() || child.empty()) continue;  // urdfdom refuses it before linking it
    const int from = id(parent);  // numbered in the order written
    edges.emplace_back(from, id(child));
  }
  const std::size_t n = names.size();
  std::vector<std::vector<int>> children(n);
  std::vector<bool> has_parent(n, false);
  for (const auto& [parent, child] : edges) {
    children[static_cast<std::size_t>(parent)].push_back(child);
    has_parent[static_cast<std::size_t>(child)] = true;
  }
  enum : char { kNew, kOnPath, kDone };
  std::vector<char> state(n, kNew);
  std::vector<std::pair<int, std::size_t>> path;  // (link, its next child to walk)
  const auto walk = [&](int root) -> std::optional<std::string> {
    if (state[static_cast<std::size_t>(root)] != kNew) return std::nullopt;
    state[static_cast<std::size_t>(root)] = kOnPath;
    path.assign(1, {root, 0});
    while (!path.empty()) {
      auto& [link, next] = path.back();
      const std::vector<int>& out = children[static_cast<std::size_t>(link)];
      if (next == out.size()) {
        state[static_cast<std::size_t>(link)] = kDone;
        path.pop_back();
        continue;
      }
      const int child = out[next++];
      if (state[static_cast<std::size_t>(child)] == kOnPath) {
        return std::string(names[static_cast<std::size_t>(child)]);
      }
      if (state[static_cast<std::size_t>(child)] == kNew) {
        state[static_cast<std::size_t>(child)] = kOnPath;
        path.emplace_back(child, 0);
      }
    }
    return std::nullopt;
  };
  for (bool roots : {true, false}) {
    for (std::size_t i = 0; i < n; ++i) {
      if (roots && has_parent[i]) continue;
      if (auto loop = walk(static_cast<int>(i))) return loop;
    }
  }
  return std::nullopt;
}

std::string LoopMessage(std::string_view link) {
  return StrCat("urdf: kinematic loop through link \"", base::ToAbsl(link), "\"");
}

// Refuses a kinematic loop among the joints the pre-scan noted, before urdfdom links it into a
// shared_ptr cycle it would leak. Link names written with entities are read as TinyXML decodes
// them (as urdfdom reads them), from its document.
absl::Status CheckNoLoop(const UrdfScan& scan, WrittenText& text) {
  std::vector<std::pair<std::string, std::string>> joints;
  if (!scan.link_names_have_entities) {
    for (const ScannedJoint& j : scan.joints) joints.emplace_back(j.parent, j.child);
  } else if (const TiXmlElement* robot = text.Document().FirstChildElement("robot")) {
    const auto link_of = [](const TiXmlElement* joint, const char* which) {
      const TiXmlElement* end = joint->FirstChildElement(which);
      const char* name = end ? end->Attribute("link") : nullptr;
      return std::string(name ? name : "");
    };
    for (const TiXmlElement* joint = robot->FirstChildElement("joint"); joint != nullptr;
         joint = joint->NextSiblingElement("joint")) {
      joints.emplace_back(link_of(joint, "parent"), link_of(joint, "child"));
    }
  }
  if (auto loop = LoopLink(joints)) return InvalidArgumentError(LoopMessage(*loop));
  return absl::OkStatus();
}

// ---- urdfdom ------------------------------------------------------------------------------------

// urdfdom's model of `text`, or why it refused it (its console_bridge messages).
struct UrdfdomParse {
  urdf::ModelInterfaceSharedPtr model;
  std::vector<std::string> messages;  // the first CollectingHandler::kKept
  std::size_t more_messages{0};
};

UrdfdomParse ParseWithUrdfdom(const std::string& text) {
  std::lock_guard<std::mutex> lock(ParseMutex());
  CollectingHandler handler;
  console_bridge::useOutputHandler(&handler);
  UrdfdomParse out;
  try {
    out.model = urdf::parseURDF(text);
  } catch (const std::exception& e) {
    handler.messages.push_back(e.what());
  }
  console_bridge::restorePreviousOutputHandler();
  out.messages = std::move(handler.messages);
  out.more_messages = handler.dropped;
  return out;
}

// Why urdfdom refused `text`: malformed XML with TinyXML's position, or urdfdom's own messages.
absl::Status Refusal(WrittenText& text, UrdfdomParse parsed) {
  const TiXmlDocument& document = text.Document();
  if (document.Error()) {
    return InvalidArgumentError(StrCat("urdf: malformed XML at line ", document.ErrorRow(),
                                       ", column ", document.ErrorCol(), ": ",
                                       document.ErrorDesc()));
  }
  std::vector<std::string>& messages = parsed.messages;
  if (messages.empty()) messages.push_back("not a valid URDF model");
  if (parsed.more_messages > 0) messages.push_back(StrCat("… (", parsed.more_messages, " more)"));
  return InvalidArgumentError(StrCat("urdf: ", absl::StrJoin(messages, "; ")));
}

}  // namespace

absl::StatusOr<Chain> ChainFromUrdf(std::string_view urdf_text) {
  if (urdf_text.size() > kMaxUrdfBytes) {
    return absl::ResourceExhaustedError(StrCat("urdf: must be <= ", kMaxUrdfBytes,
                                               " bytes (server limit), got ", urdf_text.size()));
  }
  absl::StatusOr<UrdfScan> scan = ScanUrdf(urdf_text);
  if (!scan.ok()) return scan.status();
  // Counted before urdfdom parses them (the <joint> children of the first <robot>, as urdfdom's).
  if (scan->joints.size() > static_cast<std::size_t>(kMaxUrdfJoints)) {
    return InvalidArgumentError(StrCat("urdf: ", scan->joints.size(),
                                       " <joint> elements, at most ", kMaxUrdfJoints));
  }
  const std::string text(urdf_text);
  WrittenText written(text);
  if (absl::Status s = CheckNoLoop(*scan, written); !s.ok()) return s;
  UrdfdomParse parsed = ParseWithUrdfdom(text);
  if (parsed.model == nullptr) return Refusal(written, std::move(parsed));
  // urdfdom's links hold their children by shared_ptr: unlinked when done, whatever the walk
  // found, so that no cycle outlives the model.
  const absl::Cleanup unlink = [model = parsed.model] {
    for (const auto& [name, link] : model->links_) {
      link->child_links.clear();
      link->child_joints.clear();
      link->parent_joint.reset();
    }
  };
  const urdf::ModelInterface& model = *parsed.model;
  if (model.joints_.size() > static_cast<std::size_t>(kMaxUrdfJoints)) {
    return InvalidArgumentError(StrCat("urdf: ", model.joints_.size(), " <joint> elements, at most ",
                                       kMaxUrdfJoints));
  }
  urdf::LinkConstSharedPtr link = model.getRoot();
  if (link == nullptr) return InvalidArgumentError("urdf: no root link");

  Chain chain;
  for (std::size_t k = 0; k < kIgnoredUrdfElements.size(); ++k) {
    if (const int count = scan->ignored_counts[k]; count > 0) {
      chain.ignored_elements.push_back(
          StrCat(count, " <", std::string(kIgnoredUrdfElements[k]), ">"));
    }
  }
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
  // Each step follows one joint: a link reached again, or more steps than joints, is a loop.
  std::unordered_set<const urdf::Link*> seen;
  for (std::size_t steps = 0;; ++steps) {
    if (!seen.insert(link.get()).second || steps > model.joints_.size()) {
      return InvalidArgumentError(LoopMessage(link->name));
    }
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
          auto part = Inertial(*child, frame, written);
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
        auto part = Inertial(*child, frame, written);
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

const absl::StatusOr<Chain>& ParsedUrdf::chain() const {
  std::call_once(parsed_, [this] { chain_ = ChainFromUrdf(urdf_); });
  return chain_;
}

void ShareUrdfParse(ArmSpec* spec) {
  if (spec->urdf.empty() || (spec->parsed_urdf && spec->parsed_urdf->Describes(spec->urdf))) return;
  spec->parsed_urdf = std::make_shared<const ParsedUrdf>(spec->urdf);
}

const absl::StatusOr<Chain>& BundledChain(const BundledModel& model) {
  static const auto* const chains = [] {
    auto* parsed = new std::map<std::string_view, absl::StatusOr<Chain>>();
    for (const BundledModel& m : BundledModels()) parsed->emplace(m.name, ChainFromUrdf(m.urdf));
    return parsed;
  }();
  return chains->at(model.name);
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
    const absl::StatusOr<Chain>& parsed = BundledChain(*model);
    if (!parsed.ok()) {
      return absl::Status(parsed.status().code(),
                          StrCat("model: bundled \"", spec.model, "\": ", parsed.status().message()));
    }
    chain = *parsed;
  } else if (!spec.urdf.empty()) {
    absl::StatusOr<Chain> parsed = spec.parsed_urdf && spec.parsed_urdf->Describes(spec.urdf)
                                       ? spec.parsed_urdf->chain()
                                       : ChainFromUrdf(spec.urdf);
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
