#include "scenes/arm_dynamics.h"

#include <cassert>

namespace armbench::scenes {

// Recursive Newton–Euler in link frames (Craig's outward/inward recursion, Luh–Walker–Paul):
//   outward  ω_i = Rᵀω_p + a_i q̇_i,  ω̇_i = Rᵀω̇_p + (Rᵀω_p) × a_i q̇_i + a_i q̈_i,
//            v̇_i = Rᵀ(v̇_p + ω̇_p × r_i + ω_p × (ω_p × r_i)),  v̇_base = −g (gravity as acceleration),
//            v̇_ci = v̇_i + ω̇_i × c_i + ω_i × (ω_i × c_i),  F_i = m_i v̇_ci,  N_i = I_i ω̇_i + ω_i × I_i ω_i
//   inward   f_i = F_i + R f_{i+1},  n_i = N_i + R n_{i+1} + c_i × F_i + r_{i+1} × R f_{i+1},
//            τ_i = a_iᵀ n_i
// with R = R_{p,i} = Rot(a_i, q_i) (the link frame in its parent's), r_i the joint origin in the
// parent frame (length_{i−1}·x̂; 0 for link 0, at the base origin), c_i = com_offset_i·x̂.
ArmDynamics::ArmDynamics(const ArmSpec& spec)
    : spec_(spec),
      rotation_(spec.links.size()),
      omega_(spec.links.size()),
      domega_(spec.links.size()),
      acc_(spec.links.size()),
      force_(spec.links.size()),
      torque_(spec.links.size()) {
  for (LinkSpec& link : spec_.links) {
    const double norm = link.joint_axis.norm();
    if (norm > 0.0) link.joint_axis /= norm;
  }
}

int ArmDynamics::dof() const { return static_cast<int>(spec_.links.size()); }

void ArmDynamics::InverseDynamics(const Eigen::Ref<const Eigen::VectorXd>& q,
                                  const Eigen::Ref<const Eigen::VectorXd>& dq,
                                  const Eigen::Ref<const Eigen::VectorXd>& ddq,
                                  Eigen::Ref<Eigen::VectorXd> tau) const {
  const int n = dof();
  assert(q.size() == n && dq.size() == n && ddq.size() == n && tau.size() == n);
  const Eigen::Quaterniond base(spec_.base_orientation[3], spec_.base_orientation[0],
                                spec_.base_orientation[1], spec_.base_orientation[2]);
  // Base frame: fixed, so ω = ω̇ = 0 and its "acceleration" is −g expressed in the base frame.
  Eigen::Vector3d omega_parent = Eigen::Vector3d::Zero();
  Eigen::Vector3d domega_parent = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_parent = base.normalized().toRotationMatrix().transpose() * (-spec_.gravity);

  for (int i = 0; i < n; ++i) {
    const LinkSpec& link = spec_.links[i];
    const Eigen::Vector3d& axis = link.joint_axis;
    rotation_[i] = Eigen::AngleAxisd(q[i], axis).toRotationMatrix();
    const Eigen::Matrix3d& rot = rotation_[i];  // child→parent; parent→child is rotᵀ
    const Eigen::Vector3d r(i == 0 ? 0.0 : spec_.links[i - 1].length, 0.0, 0.0);

    const Eigen::Vector3d omega_in = rot.transpose() * omega_parent;
    omega_[i] = omega_in + axis * dq[i];
    domega_[i] = rot.transpose() * domega_parent + omega_in.cross(axis * dq[i]) + axis * ddq[i];
    acc_[i] = rot.transpose() *
              (acc_parent + domega_parent.cross(r) + omega_parent.cross(omega_parent.cross(r)));

    const Eigen::Vector3d c(link.com_offset, 0.0, 0.0);
    const Eigen::Vector3d acc_com = acc_[i] + domega_[i].cross(c) + omega_[i].cross(omega_[i].cross(c));
    const Eigen::Vector3d inertia_omega = link.inertia_diag.cwiseProduct(omega_[i]);
    force_[i] = link.mass * acc_com;
    torque_[i] = link.inertia_diag.cwiseProduct(domega_[i]) + omega_[i].cross(inertia_omega);

    omega_parent = omega_[i];
    domega_parent = domega_[i];
    acc_parent = acc_[i];
  }

  // Inward: force_/torque_ become the force/moment the parent exerts on link i (about its joint).
  Eigen::Vector3d f_child = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_child = Eigen::Vector3d::Zero();
  for (int i = n - 1; i >= 0; --i) {
    const LinkSpec& link = spec_.links[i];
    const Eigen::Vector3d c(link.com_offset, 0.0, 0.0);
    const Eigen::Vector3d r_child(link.length, 0.0, 0.0);
    Eigen::Vector3d f_in = Eigen::Vector3d::Zero();
    Eigen::Vector3d n_in = Eigen::Vector3d::Zero();
    if (i + 1 < n) {
      f_in = rotation_[i + 1] * f_child;
      n_in = rotation_[i + 1] * n_child;
    }
    const Eigen::Vector3d f = force_[i] + f_in;
    const Eigen::Vector3d moment = torque_[i] + n_in + c.cross(force_[i]) + r_child.cross(f_in);
    force_[i] = f;
    torque_[i] = moment;
    tau[i] = link.joint_axis.dot(moment);
    f_child = f;
    n_child = moment;
  }
}

Eigen::MatrixXd ArmDynamics::MassMatrix(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  const int n = dof();
  // M e_j = τ(q, 0, e_j) − τ(q, 0, 0): the bias G(q) removed column by column.
  Eigen::MatrixXd mass(n, n);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd bias(n), column(n), unit(n);
  InverseDynamics(q, zero, zero, bias);
  for (int j = 0; j < n; ++j) {
    unit.setZero();
    unit[j] = 1.0;
    InverseDynamics(q, zero, unit, column);
    mass.col(j) = column - bias;
  }
  return mass;
}

}  // namespace armbench::scenes
