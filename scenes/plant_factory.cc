#include "scenes/plant_factory.h"

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "base/check.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "scenes/bullet_arm.h"
#include "scenes/mimo_plant.h"
#include "scenes/urdf_arm.h"

namespace armbench::scenes {
namespace plant_factory_internal {
namespace {

// "3-joint arm" / "2-joint paper_mimo2 plant", for size errors.
std::string Describe(const SceneSpec& spec, int m) {
  return spec.kind == SceneKind::kArm ? absl::StrCat(m, "-joint arm")
                                      : absl::StrCat(m, "-joint paper_mimo2 plant");
}

absl::Status CheckInitial(const Eigen::VectorXd& v, const base::FieldPath& field,
                          const SceneSpec& spec, int m) {
  if (v.size() != m) {
    return base::Check::Invalid(field,
                                absl::StrCat(v.size(), " values for a ", Describe(spec, m)));
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (absl::Status s = base::Check::Finite(field.Index(static_cast<std::size_t>(i)), v[i]);
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

}  // namespace
}  // namespace plant_factory_internal

namespace {

// A status whose message names a field relative to the arm ("urdf: …") moved under `path`.
absl::Status UnderPath(const absl::Status& status, const base::FieldPath& path) {
  return absl::Status(status.code(), absl::StrCat(path.str(), ".", status.message()));
}

}  // namespace

absl::StatusOr<int> SceneDof(const SceneSpec& spec, const base::FieldPath& path) {
  switch (spec.kind) {
    case SceneKind::kArm: {
      if (spec.arm.links.empty() && spec.arm.urdf.empty() && spec.arm.model.empty()) {
        return base::Check::Invalid(path.Field("arm").Field("links"),
                                    "must have at least 1 link, got 0");
      }
      if (spec.arm.urdf.empty() && spec.arm.model.empty()) {
        return static_cast<int>(spec.arm.links.size());
      }
      absl::StatusOr<Chain> chain = BuildChain(spec.arm);
      if (!chain.ok()) return UnderPath(chain.status(), path.Field("arm"));
      return static_cast<int>(chain->links.size());
    }
    case SceneKind::kPaperMimo2:
      return 2;
  }
  return base::Check::Invalid(path.Field("kind"), "unknown scene kind");
}

absl::StatusOr<std::unique_ptr<Plant>> CreatePlant(const SceneSpec& spec,
                                                   const base::FieldPath& path) {
  absl::StatusOr<int> m = SceneDof(spec, path);
  if (!m.ok()) return m.status();
  if (absl::Status s = plant_factory_internal::CheckInitial(spec.q0, path.Field("q0"), spec, *m);
      !s.ok()) {
    return s;
  }
  // An empty dq0 is an arm at rest (the default); any other size must match the plant's.
  const Eigen::VectorXd dq0 = spec.dq0.size() == 0 ? Eigen::VectorXd::Zero(*m) : spec.dq0;
  if (absl::Status s = plant_factory_internal::CheckInitial(dq0, path.Field("dq0"), spec, *m);
      !s.ok()) {
    return s;
  }
  std::unique_ptr<Plant> plant;
  switch (spec.kind) {
    case SceneKind::kArm: {
      absl::StatusOr<Chain> chain = BuildChain(spec.arm);
      if (!chain.ok()) return UnderPath(chain.status(), path.Field("arm"));
      absl::StatusOr<std::unique_ptr<BulletArm>> arm = BulletArm::Create(*chain);
      if (!arm.ok()) return UnderPath(arm.status(), path.Field("arm"));
      plant = *std::move(arm);
      break;
    }
    case SceneKind::kPaperMimo2:
      plant = std::make_unique<PaperMimo2Plant>();
      break;
  }
  if (plant == nullptr) return base::Check::Invalid(path.Field("kind"), "unknown scene kind");
  plant->Reset(spec.q0, dq0);
  return plant;
}

absl::Status ApplyEffortLimits(const SceneSpec& spec, FaultScenarioSpec* faults) {
  if (spec.kind != SceneKind::kArm || !spec.arm.saturate_at_effort_limits) return absl::OkStatus();
  if (spec.arm.urdf.empty() && spec.arm.model.empty()) {
    return absl::InvalidArgumentError(
        "scene.arm.saturate_at_effort_limits: needs a URDF arm (scene.arm.urdf or model)");
  }
  if (!faults->saturation_limits.empty()) {
    return absl::InvalidArgumentError(
        "scene.arm.saturate_at_effort_limits: must be false when faults.saturation_limits is "
        "given");
  }
  absl::StatusOr<Chain> chain = BuildChain(spec.arm);
  if (!chain.ok()) {
    return absl::Status(chain.status().code(),
                        absl::StrCat("scene.arm.", chain.status().message()));
  }
  std::vector<double> limits;
  for (const ChainLink& link : chain->links) {
    if (!std::isfinite(link.effort_limit)) {
      return absl::InvalidArgumentError(
          absl::StrCat("scene.arm.saturate_at_effort_limits: joint \"", link.joint_name,
                       "\" has no <limit effort>"));
    }
    limits.push_back(link.effort_limit);
  }
  faults->saturation_limits = std::move(limits);
  return absl::OkStatus();
}

}  // namespace armbench::scenes
