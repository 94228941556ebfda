#pragma once
// An independent model of the planar 3-link arm for the physics tests: M(q), C(q,q̇)q̇, G(q)
// derived by hand from the Lagrangian (relative angles, I_i about the COM, gravity −g·ŷ), and
// an RK4 integrator of M q̈ + C q̇ + G = τ. Shares no code with scenes/.

#include <Eigen/Dense>
#include <cmath>
#include <functional>

#include "scenes/specs.h"

namespace armbench::scenes::testing {

struct PlanarArm3 {
  double m[3], l[3], c[3], inertia[3];  ///< mass, length, COM offset, I_zz about the COM
  double g{9.81};                       ///< gravity along −y [m/s²]

  static PlanarArm3 FromSpec(const ArmSpec& spec) {
    PlanarArm3 a;
    for (int i = 0; i < 3; ++i) {
      a.m[i] = spec.links[i].mass;
      a.l[i] = spec.links[i].length;
      a.c[i] = spec.links[i].com_offset;
      a.inertia[i] = spec.links[i].inertia_diag.z();
    }
    a.g = -spec.gravity.y();
    return a;
  }

  // With θ1 = q1, θ2 = q1 + q2, θ3 = q1 + q2 + q3 the COMs are at
  //   p1 = c1 e(θ1),  p2 = l1 e(θ1) + c2 e(θ2),  p3 = l1 e(θ1) + l2 e(θ2) + c3 e(θ3),
  // e(θ) = (cos θ, sin θ); T = ½ Σ m_i |ṗ_i|² + ½ Σ I_i θ̇_i², V = g Σ m_i p_i,y.
  Eigen::Matrix3d Mass(const Eigen::Vector3d& q) const {
    const double c2 = std::cos(q[1]), c3 = std::cos(q[2]), c23 = std::cos(q[1] + q[2]);
    const double I1 = inertia[0], I2 = inertia[1], I3 = inertia[2];
    const double a = m[2] * l[0] * c[2] * c23, b = m[2] * l[1] * c[2] * c3;
    Eigen::Matrix3d M;
    M(0, 0) = I1 + I2 + I3 + m[0] * c[0] * c[0] +
              m[1] * (l[0] * l[0] + c[1] * c[1] + 2 * l[0] * c[1] * c2) +
              m[2] * (l[0] * l[0] + l[1] * l[1] + c[2] * c[2] + 2 * l[0] * l[1] * c2) + 2 * a +
              2 * b;
    M(0, 1) = I2 + I3 + m[1] * (c[1] * c[1] + l[0] * c[1] * c2) +
              m[2] * (l[1] * l[1] + c[2] * c[2] + l[0] * l[1] * c2) + a + 2 * b;
    M(0, 2) = I3 + m[2] * c[2] * c[2] + a + b;
    M(1, 1) = I2 + I3 + m[1] * c[1] * c[1] + m[2] * (l[1] * l[1] + c[2] * c[2]) + 2 * b;
    M(1, 2) = I3 + m[2] * c[2] * c[2] + b;
    M(2, 2) = I3 + m[2] * c[2] * c[2];
    M(1, 0) = M(0, 1);
    M(2, 0) = M(0, 2);
    M(2, 1) = M(1, 2);
    return M;
  }

  // ∂M/∂q_k (M depends on q2, q3 only), differentiated by hand from Mass().
  Eigen::Matrix3d MassDerivative(const Eigen::Vector3d& q, int k) const {
    Eigen::Matrix3d d = Eigen::Matrix3d::Zero();
    if (k == 0) return d;
    const double s2 = std::sin(q[1]), s3 = std::sin(q[2]), s23 = std::sin(q[1] + q[2]);
    const double da = -m[2] * l[0] * c[2] * s23;  // ∂a/∂q2 = ∂a/∂q3
    const double db = -m[2] * l[1] * c[2] * s3;   // ∂b/∂q3 (b does not depend on q2)
    if (k == 1) {
      const double dm2 = -m[1] * l[0] * c[1] * s2 - m[2] * l[0] * l[1] * s2;
      d(0, 0) = 2 * dm2 + 2 * da;
      d(0, 1) = dm2 + da;
      d(0, 2) = da;
    } else {
      d(0, 0) = 2 * da + 2 * db;
      d(0, 1) = da + 2 * db;
      d(0, 2) = da + db;
      d(1, 1) = 2 * db;
      d(1, 2) = db;
    }
    d(1, 0) = d(0, 1);
    d(2, 0) = d(0, 2);
    d(2, 1) = d(1, 2);
    return d;
  }

  // (C q̇)_i = Σ_jk Γ_ijk q̇_j q̇_k, Γ_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i).
  Eigen::Vector3d Coriolis(const Eigen::Vector3d& q, const Eigen::Vector3d& dq) const {
    Eigen::Matrix3d dM[3];
    for (int k = 0; k < 3; ++k) dM[k] = MassDerivative(q, k);
    Eigen::Vector3d h = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          h[i] += 0.5 * (dM[k](i, j) + dM[j](i, k) - dM[i](j, k)) * dq[j] * dq[k];
    return h;
  }

  Eigen::Vector3d Gravity(const Eigen::Vector3d& q) const {
    const double k1 = std::cos(q[0]), k2 = std::cos(q[0] + q[1]), k3 = std::cos(q[0] + q[1] + q[2]);
    Eigen::Vector3d G;
    G[2] = g * m[2] * c[2] * k3;
    G[1] = g * ((m[1] * c[1] + m[2] * l[1]) * k2 + m[2] * c[2] * k3);
    G[0] = g * ((m[0] * c[0] + (m[1] + m[2]) * l[0]) * k1 + (m[1] * c[1] + m[2] * l[1]) * k2 +
                m[2] * c[2] * k3);
    return G;
  }

  double Energy(const Eigen::Vector3d& q, const Eigen::Vector3d& dq) const {
    const double t1 = q[0], t2 = q[0] + q[1], t3 = q[0] + q[1] + q[2];
    const double y = g * (m[0] * c[0] * std::sin(t1) + m[1] * (l[0] * std::sin(t1) + c[1] * std::sin(t2)) +
                          m[2] * (l[0] * std::sin(t1) + l[1] * std::sin(t2) + c[2] * std::sin(t3)));
    return 0.5 * dq.dot(Mass(q) * dq) + y;
  }

  Eigen::Vector3d Acceleration(const Eigen::Vector3d& q, const Eigen::Vector3d& dq,
                               const Eigen::Vector3d& tau) const {
    return Mass(q).ldlt().solve(tau - Coriolis(q, dq) - Gravity(q));
  }

  /// Classical RK4 on (q, q̇) over [0, duration] with torque tau(t); returns (q, q̇) at the end.
  void Rk4(Eigen::Vector3d& q, Eigen::Vector3d& dq, double duration, double h,
           const std::function<Eigen::Vector3d(double)>& tau) const {
    const long steps = std::lround(duration / h);
    double t = 0.0;
    for (long s = 0; s < steps; ++s, t = static_cast<double>(s) * h) {
      const Eigen::Vector3d k1q = dq, k1v = Acceleration(q, dq, tau(t));
      const Eigen::Vector3d q2 = q + 0.5 * h * k1q, v2 = dq + 0.5 * h * k1v;
      const Eigen::Vector3d k2q = v2, k2v = Acceleration(q2, v2, tau(t + 0.5 * h));
      const Eigen::Vector3d q3 = q + 0.5 * h * k2q, v3 = dq + 0.5 * h * k2v;
      const Eigen::Vector3d k3q = v3, k3v = Acceleration(q3, v3, tau(t + 0.5 * h));
      const Eigen::Vector3d q4 = q + h * k3q, v4 = dq + h * k3v;
      const Eigen::Vector3d k4q = v4, k4v = Acceleration(q4, v4, tau(t + h));
      q += h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q);
      dq += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
};

/// Table I of the paper, written out (m_i = 0.5 kg, l_i = 1 m, l_ci = 0.5 m, I_i = 1.5, 1, 0.5).
inline ArmSpec TableIArm() {
  ArmSpec spec;
  const double izz[3] = {1.5, 1.0, 0.5};
  for (double i : izz) {
    spec.links.push_back(LinkSpec{.mass = 0.5,
                                  .length = 1.0,
                                  .com_offset = 0.5,
                                  .inertia_diag = Eigen::Vector3d(i, i, i),
                                  .joint_axis = Eigen::Vector3d::UnitZ()});
  }
  spec.gravity = Eigen::Vector3d(0.0, -9.81, 0.0);
  return spec;
}

}  // namespace armbench::scenes::testing
