#pragma once

#include <Eigen/Core>
#include <memory>

#include "absl/status/statusor.h"
#include "base/field_path.h"
#include "controllers/arm_model.h"
#include "controllers/controller.h"

namespace armbench::controllers {

/// u = −Kp·e − Kd·ė, Kp = kp·I, Kd = kd·I.
struct PdParams {
  double kp{400.0};  ///< proportional gain kp > 0 [N·m/rad]
  double kd{40.0};   ///< derivative gain kd ≥ 0 [N·m·s/rad]
};
/// Errors name the field under `path`.
absl::Status Validate(const PdParams& p, const base::FieldPath& path = {});

class Pd final : public Controller {
 public:
  static absl::StatusOr<std::unique_ptr<Pd>> Create(const PdParams& p, int m,
                                                    const base::FieldPath& path = {});
  int dof() const override;
  void reset() override;
  /// Declares no signals of its own (no filtered error, no adaptive state).
  void compute(const ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
               std::span<double> states) override;

 private:
  Pd(const PdParams& p, int m);
  PdParams p_;
  int m_;
};

/// u = M(q)(q̈_d − Kp·e − Kd·ė) + C(q,q̇)q̇ + G(q), from the nominal arm's model: an oracle that
/// knows the arm but not the faults or the disturbance.
struct ComputedTorqueParams {
  double kp{400.0};  ///< kp > 0 [1/s²]
  double kd{40.0};   ///< kd ≥ 0 [1/s]
};
absl::Status Validate(const ComputedTorqueParams& p, const base::FieldPath& path = {});

class ComputedTorque final : public Controller {
 public:
  /// model: outlives the controller.
  static absl::StatusOr<std::unique_ptr<ComputedTorque>> Create(
      const ComputedTorqueParams& p, const ArmModel* model, const base::FieldPath& path = {});
  int dof() const override;
  void reset() override;
  void compute(const ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
               std::span<double> states) override;

 private:
  ComputedTorque(const ComputedTorqueParams& p, const ArmModel* model);
  ComputedTorqueParams p_;
  const ArmModel* model_;
  std::unique_ptr<ArmModel::Data> model_data_;  // the model's working memory in this run
  Eigen::VectorXd ddq_cmd_;
};

}  // namespace armbench::controllers
