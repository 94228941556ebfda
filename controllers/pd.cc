#include "controllers/pd.h"

#include "base/check.h"

namespace armbench::controllers {

absl::Status Validate(const PdParams& p, const base::FieldPath& path) {
  if (absl::Status st = base::Check::Positive(path.Field("kp"), p.kp); !st.ok()) return st;
  return base::Check::NonNegative(path.Field("kd"), p.kd);
}

absl::StatusOr<std::unique_ptr<Pd>> Pd::Create(const PdParams& p, int m,
                                               const base::FieldPath& path) {
  if (absl::Status st = base::Check::AtLeast(base::FieldPath().Field("m"), m, 1); !st.ok()) {
    return st;
  }
  if (absl::Status st = Validate(p, path); !st.ok()) return st;
  return std::unique_ptr<Pd>(new Pd(p, m));
}

Pd::Pd(const PdParams& p, int m) : p_(p), m_(m) {}

int Pd::dof() const { return m_; }

void Pd::reset() {}

void Pd::compute(const ControlInput& in, double /*h*/, Eigen::Ref<Eigen::VectorXd> u,
                 std::span<double> /*states: none*/) {
  u = -p_.kp * (in.q - in.q_ref) - p_.kd * (in.dq - in.dq_ref);  // u = −Kp·e − Kd·ė
}

absl::Status Validate(const ComputedTorqueParams& p, const base::FieldPath& path) {
  if (absl::Status st = base::Check::Positive(path.Field("kp"), p.kp); !st.ok()) return st;
  return base::Check::NonNegative(path.Field("kd"), p.kd);
}

absl::StatusOr<std::unique_ptr<ComputedTorque>> ComputedTorque::Create(
    const ComputedTorqueParams& p, const ArmModel* model, const base::FieldPath& path) {
  if (model == nullptr) return absl::InvalidArgumentError("model: must not be null");
  if (absl::Status st = base::Check::AtLeast(base::FieldPath().Field("model").Field("dof"),
                                             model->dof(), 1);
      !st.ok()) {
    return st;
  }
  if (absl::Status st = Validate(p, path); !st.ok()) return st;
  return std::unique_ptr<ComputedTorque>(new ComputedTorque(p, model));
}

ComputedTorque::ComputedTorque(const ComputedTorqueParams& p, const ArmModel* model)
    : p_(p), model_(model), model_data_(model->MakeData()), ddq_cmd_(model->dof()) {}

int ComputedTorque::dof() const { return model_->dof(); }

void ComputedTorque::reset() {}

void ComputedTorque::compute(const ControlInput& in, double /*h*/,
                             Eigen::Ref<Eigen::VectorXd> u, std::span<double> /*states: none*/) {
  // u = M(q)(q̈_d − Kp·e − Kd·ė) + C(q,q̇)q̇ + G(q) = InverseDynamics(q, q̇, q̈_cmd).
  ddq_cmd_ = in.ddq_ref - p_.kp * (in.q - in.q_ref) - p_.kd * (in.dq - in.dq_ref);
  model_->InverseDynamics(*model_data_, in.q, in.dq, ddq_cmd_, u);
}

}  // namespace armbench::controllers
