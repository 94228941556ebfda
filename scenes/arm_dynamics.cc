#include "scenes/arm_dynamics.h"

#include <cassert>
#include <utility>

namespace armbench::scenes {

Chain ChainFromLinks(const ArmSpec& spec) {
  Chain chain;
  for (std::size_t i = 0; i < spec.links.size(); ++i) {
    const LinkSpec& link = spec.links[i];
    ChainLink out;
    out.joint_name = "links[" + std::to_string(i) + "]";
    out.link_name = out.joint_name;
    out.type = JointType::kRevolute;
    out.origin_translation =
        i == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(spec.links[i - 1].length, 0.0, 0.0);
    const double norm = link.joint_axis.norm();
    out.axis = norm > 0.0 ? Eigen::Vector3d(link.joint_axis / norm) : link.joint_axis;
    out.mass = link.mass;
    out.com = Eigen::Vector3d(link.com_offset, 0.0, 0.0);
    out.inertia = link.inertia_diag.asDiagonal();
    chain.links.push_back(std::move(out));
  }
  chain.base_position = spec.base_position;
  const Eigen::Vector4d& o = spec.base_orientation;  // (x, y, z, w)
  chain.base_orientation = Eigen::Quaterniond(o[3], o[0], o[1], o[2]).normalized();
  chain.gravity = spec.gravity;
  return chain;
}

// Recursive Newton–Euler in link frames (Craig's outward/inward recursion, Luh–Walker–Paul),
// with R = R_{p,i}(q) the link frame in its parent's and r_i the joint origin in the parent:
//   revolute   R = R0_i·Rot(a_i, q_i), r_i = p_i;   prismatic  R = R0_i, r_i = p_i + R0_i a_i q_i
//   outward  ω_i = Rᵀω_p (+ a_i q̇_i),  ω̇_i = Rᵀω̇_p (+ (Rᵀω_p) × a_i q̇_i + a_i q̈_i)   [revolute]
//            v̇_i = Rᵀ(v̇_p + ω̇_p × r_i + ω_p × (ω_p × r_i))
//                  (+ 2ω_i × a_i q̇_i + a_i q̈_i)                                   [prismatic]
//            v̇_base = −g (gravity as acceleration),
//            v̇_ci = v̇_i + ω̇_i × c_i + ω_i × (ω_i × c_i),  F_i = m_i v̇_ci,  N_i = I_i ω̇_i + ω_i × I_i ω_i
//   inward   f_i = F_i + R f_{i+1},  n_i = N_i + R n_{i+1} + c_i × F_i + r_{i+1} × R f_{i+1},
//            τ_i = a_iᵀ n_i (revolute) or a_iᵀ f_i (prismatic), + d_i q̇_i + f_i sgn(q̇_i)
// with c_i the COM and I_i the inertia about it, both in link i's frame.
ArmDynamics::ArmDynamics(const ArmSpec& spec) : ArmDynamics(ChainFromLinks(spec)) {}

ArmDynamicsData::ArmDynamicsData(std::size_t links)
    : rotation(links),
      offset(links + 1, Eigen::Vector3d::Zero()),
      omega(links),
      domega(links),
      acc(links),
      force(links),
      torque(links) {}

ArmDynamics::ArmDynamics(Chain chain) : chain_(std::move(chain)) {
  for (ChainLink& link : chain_.links) {
    const double norm = link.axis.norm();
    if (norm > 0.0) link.axis /= norm;
  }
}

int ArmDynamics::dof() const { return static_cast<int>(chain_.links.size()); }

std::unique_ptr<controllers::ArmModel::Data> ArmDynamics::MakeData() const {
  return std::make_unique<ArmDynamicsData>(chain_.links.size());
}

void ArmDynamics::InverseDynamics(Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                                  const Eigen::Ref<const Eigen::VectorXd>& dq,
                                  const Eigen::Ref<const Eigen::VectorXd>& ddq,
                                  Eigen::Ref<Eigen::VectorXd> tau) const {
  const int n = dof();
  assert(q.size() == n && dq.size() == n && ddq.size() == n && tau.size() == n);
  // From this model's MakeData() (UBSan's vptr check verifies the cast in the sanitizer build).
  auto& d = static_cast<ArmDynamicsData&>(data);
  assert(d.rotation.size() == chain_.links.size());
  // Base frame: fixed, so ω = ω̇ = 0 and its "acceleration" is −g expressed in the base frame.
  Eigen::Vector3d omega_parent = Eigen::Vector3d::Zero();
  Eigen::Vector3d domega_parent = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_parent = chain_.base_orientation.conjugate() * (-chain_.gravity);

  for (int i = 0; i < n; ++i) {
    const ChainLink& link = chain_.links[i];
    const Eigen::Vector3d& axis = link.axis;
    const bool revolute = link.type == JointType::kRevolute;
    if (revolute) {
      d.rotation[i] = link.origin_rotation * Eigen::AngleAxisd(q[i], axis).toRotationMatrix();
      d.offset[i] = link.origin_translation;
    } else {
      d.rotation[i] = link.origin_rotation;
      d.offset[i] = link.origin_translation + link.origin_rotation * (axis * q[i]);
    }
    const Eigen::Matrix3d& rot = d.rotation[i];  // child→parent; parent→child is rotᵀ
    const Eigen::Vector3d& r = d.offset[i];

    const Eigen::Vector3d omega_in = rot.transpose() * omega_parent;
    d.acc[i] = rot.transpose() *
               (acc_parent + domega_parent.cross(r) + omega_parent.cross(omega_parent.cross(r)));
    if (revolute) {
      d.omega[i] = omega_in + axis * dq[i];
      d.domega[i] =
          rot.transpose() * domega_parent + omega_in.cross(axis * dq[i]) + axis * ddq[i];
    } else {
      d.omega[i] = omega_in;
      d.domega[i] = rot.transpose() * domega_parent;
      d.acc[i] += 2.0 * d.omega[i].cross(axis * dq[i]) + axis * ddq[i];
    }

    const Eigen::Vector3d& c = link.com;
    const Eigen::Vector3d acc_com =
        d.acc[i] + d.domega[i].cross(c) + d.omega[i].cross(d.omega[i].cross(c));
    d.force[i] = link.mass * acc_com;
    d.torque[i] = link.inertia * d.domega[i] + d.omega[i].cross(link.inertia * d.omega[i]);

    omega_parent = d.omega[i];
    domega_parent = d.domega[i];
    acc_parent = d.acc[i];
  }

  // Inward: d.force/d.torque become the force/moment the parent exerts on link i (about its
  // joint).
  Eigen::Vector3d f_child = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_child = Eigen::Vector3d::Zero();
  for (int i = n - 1; i >= 0; --i) {
    const ChainLink& link = chain_.links[i];
    const Eigen::Vector3d& c = link.com;
    Eigen::Vector3d f_in = Eigen::Vector3d::Zero();
    Eigen::Vector3d n_in = Eigen::Vector3d::Zero();
    Eigen::Vector3d r_child = Eigen::Vector3d::Zero();
    if (i + 1 < n) {
      f_in = d.rotation[i + 1] * f_child;
      n_in = d.rotation[i + 1] * n_child;
      r_child = d.offset[i + 1];
    }
    const Eigen::Vector3d f = d.force[i] + f_in;
    const Eigen::Vector3d moment =
        d.torque[i] + n_in + c.cross(d.force[i]) + r_child.cross(f_in);
    d.force[i] = f;
    d.torque[i] = moment;
    const double joint = link.type == JointType::kRevolute ? link.axis.dot(moment)
                                                           : link.axis.dot(f);
    const double sign = dq[i] > 0.0 ? 1.0 : (dq[i] < 0.0 ? -1.0 : 0.0);
    tau[i] = joint + link.damping * dq[i] + link.friction * sign;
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
  ArmDynamicsData data(chain_.links.size());
  InverseDynamics(data, q, zero, zero, bias);
  for (int j = 0; j < n; ++j) {
    unit.setZero();
    unit[j] = 1.0;
    InverseDynamics(data, q, zero, unit, column);
    mass.col(j) = column - bias;
  }
  return mass;
}

}  // namespace armbench::scenes
