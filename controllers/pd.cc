#include "controllers/pd.h"

#include "controllers/param_check.h"

namespace armbench::controllers {

absl::Status Validate(const PdParams& p) {
  if (absl::Status st = internal::CheckPositive("kp", p.kp); !st.ok()) return st;
  return internal::CheckNonNegative("kd", p.kd);
}

absl::StatusOr<std::unique_ptr<Pd>> Pd::Create(const PdParams& p, int m) {
  if (absl::Status st = internal::CheckDof("m", m); !st.ok()) return st;
  if (absl::Status st = Validate(p); !st.ok()) return st;
  return std::unique_ptr<Pd>(new Pd(p, m));
}

Pd::Pd(const PdParams& p, int m) : p_(p), m_(m) {}

int Pd::dof() const { return m_; }

void Pd::reset() {}

void Pd::compute(const ControlInput& in, double /*h*/, Eigen::Ref<Eigen::VectorXd> u,
                 std::span<double> /*states: none*/) {
  u = -p_.kp * (in.q - in.q_ref) - p_.kd * (in.dq - in.dq_ref);  // u = −Kp·e − Kd·ė
}

absl::Status Validate(const ComputedTorqueParams& p) {
  if (absl::Status st = internal::CheckPositive("kp", p.kp); !st.ok()) return st;
  return internal::CheckNonNegative("kd", p.kd);
}

absl::StatusOr<std::unique_ptr<ComputedTorque>> ComputedTorque::Create(
    const ComputedTorqueParams& p, const ArmModel* model) {
  if (model == nullptr) return absl::InvalidArgumentError("model: must not be null");
  if (absl::Status st = internal::CheckDof("model: dof", model->dof()); !st.ok()) return st;
  if (absl::Status st = Validate(p); !st.ok()) return st;
  return std::unique_ptr<ComputedTorque>(new ComputedTorque(p, model));
}

ComputedTorque::ComputedTorque(const ComputedTorqueParams& p, const ArmModel* model)
    : p_(p), model_(model), ddq_cmd_(model->dof()) {}

int ComputedTorque::dof() const { return model_->dof(); }

void ComputedTorque::reset() {}

void ComputedTorque::compute(const ControlInput& in, double /*h*/,
                             Eigen::Ref<Eigen::VectorXd> u, std::span<double> /*states: none*/) {
  // u = M(q)(q̈_d − Kp·e − Kd·ė) + C(q,q̇)q̇ + G(q) = InverseDynamics(q, q̇, q̈_cmd).
  ddq_cmd_ = in.ddq_ref - p_.kp * (in.q - in.q_ref) - p_.kd * (in.dq - in.dq_ref);
  model_->InverseDynamics(in.q, in.dq, ddq_cmd_, u);
}

}  // namespace armbench::controllers
