#include "config/urdf_models.h"

#include <string>

#include "absl/strings/str_cat.h"
#include "scenes/model_catalogue.h"
#include "scenes/urdf_arm.h"

namespace armbench::config {

absl::Status ApplyArmDescription(const v1::ArmSpec& arm, scenes::ArmSpec* spec) {
  if (arm.urdf().size() > scenes::kMaxUrdfBytes) {
    return absl::ResourceExhaustedError(absl::StrCat("scene.arm.urdf: must be <= ",
                                                     scenes::kMaxUrdfBytes,
                                                     " bytes (server limit), got ",
                                                     arm.urdf().size()));
  }
  const int given = (arm.links_size() > 0 ? 1 : 0) + (arm.urdf().empty() ? 0 : 1) +
                    (arm.model().empty() ? 0 : 1);
  if (given > 1) {
    return absl::InvalidArgumentError(
        "scene.arm: give one of links, urdf and model, not several");
  }
  if (given == 1) {
    spec->links.clear();
    spec->urdf = arm.urdf();
    spec->model = arm.model();
    // Parsed on its first build, after admission, once for every copy of the spec.
    scenes::ShareUrdfParse(spec);
  }
  if (arm.has_saturate_at_effort_limits()) {
    spec->saturate_at_effort_limits = arm.saturate_at_effort_limits();
  }
  return absl::OkStatus();
}

void ExportArmDescription(const scenes::ArmSpec& spec, v1::ArmSpec* out) {
  out->set_urdf(spec.urdf);
  out->set_model(spec.model);
  out->set_saturate_at_effort_limits(spec.saturate_at_effort_limits);
}

void UrdfParses::Share(scenes::ArmSpec* spec) {
  if (spec->urdf.empty()) return;
  if (const auto it = parses_.find(std::string_view(spec->urdf)); it != parses_.end()) {
    spec->parsed_urdf = it->second;
    return;
  }
  scenes::ShareUrdfParse(spec);
  parses_.emplace(spec->parsed_urdf->text(), spec->parsed_urdf);  // keyed by the parse's copy
}

v1::ListModelsResponse DescribeModels() {
  v1::ListModelsResponse out;
  for (const scenes::BundledModel& model : scenes::BundledModels()) {
    v1::ModelInfo* info = out.add_models();
    info->set_name(std::string(model.name));
    info->set_description(std::string(model.description));
    info->set_urdf(std::string(model.urdf));
    const absl::StatusOr<scenes::Chain>& chain = scenes::BundledChain(model);
    if (!chain.ok()) continue;  // a bundled file always parses (tests/scenes)
    info->set_dof(static_cast<int>(chain->links.size()));
    for (const scenes::ChainLink& link : chain->links) {
      v1::JointInfo* joint = info->add_joints();
      joint->set_name(link.joint_name);
      joint->set_type(link.type == scenes::JointType::kPrismatic ? "prismatic" : "revolute");
      joint->set_lower(link.lower);
      joint->set_upper(link.upper);
      joint->set_velocity_limit(link.velocity_limit);
      joint->set_effort_limit(link.effort_limit);
      joint->set_damping(link.damping);
      joint->set_friction(link.friction);
    }
  }
  return out;
}

}  // namespace armbench::config
