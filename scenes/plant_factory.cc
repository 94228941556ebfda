#include "scenes/plant_factory.h"

#include <Eigen/Eigenvalues>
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

absl::Status ValidatePayloads(const SceneSpec& spec, const base::FieldPath& path) {
  using base::Check;
  const base::FieldPath list = path.Field("payloads");
  if (!spec.payloads.empty() && spec.kind != SceneKind::kArm) {
    return Check::Invalid(list, "payload events need an arm scene (the paper_mimo2 plant is an "
                                "analytic model with no links to carry a payload)");
  }
  for (std::size_t i = 0; i < spec.payloads.size(); ++i) {
    const PayloadSpec& p = spec.payloads[i];
    const base::FieldPath at = list.Index(i);
    if (absl::Status s = Check::NonNegative(at.Field("t"), p.t); !s.ok()) return s;
    if (i > 0 && p.t < spec.payloads[i - 1].t) {
      return Check::Violated(at.Field("t"),
                             absl::StrCat(">= payloads[", i - 1, "].t = ",
                                          base::Shortest(spec.payloads[i - 1].t),
                                          " (events in time order)"),
                             p.t);
    }
    if (absl::Status s = Check::Positive(at.Field("mass"), p.mass); !s.ok()) return s;
    static constexpr const char* kAxes[] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      if (absl::Status s = Check::Finite(at.Field("com").Field(kAxes[k]), p.com[k]); !s.ok()) {
        return s;
      }
    }
    if (!p.inertia.allFinite()) return Check::Invalid(at.Field("inertia"), "must be finite");
    // Symmetric by construction (the proto gives the diagonal and the products); positive
    // definite: Cholesky succeeds, the eigenvalues named otherwise.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(p.inertia);
    if (!(eigen.eigenvalues().minCoeff() > 0.0)) {
      const Eigen::Vector3d ev = eigen.eigenvalues();
      return Check::Invalid(
          at.Field("inertia"),
          absl::StrCat("must be positive definite (every eigenvalue > 0), got eigenvalues (",
                       base::Shortest(ev[0]), ", ", base::Shortest(ev[1]), ", ",
                       base::Shortest(ev[2]), ") kg·m²"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<Plant>> CreatePlant(const SceneSpec& spec,
                                                   const base::FieldPath& path) {
  absl::StatusOr<int> m = SceneDof(spec, path);
  if (!m.ok()) return m.status();
  if (absl::Status s = ValidatePayloads(spec, path); !s.ok()) return s;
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
