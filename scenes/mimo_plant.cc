#include "scenes/mimo_plant.h"

#include <cassert>
#include <cmath>

namespace armbench::scenes {

PaperMimo2Plant::PaperMimo2Plant() : x1_(Eigen::VectorXd::Zero(2)), x2_(Eigen::VectorXd::Zero(2)) {}

void PaperMimo2Plant::Reset(const Eigen::Ref<const Eigen::VectorXd>& q0,
                            const Eigen::Ref<const Eigen::VectorXd>& dq0) {
  assert(q0.size() == 2 && dq0.size() == 2);
  x1_ = q0;  // same size: no reallocation
  x2_ = dq0;
}

namespace {

// g(x̄, t) of (afs1).
Eigen::Matrix2d MimoGain(double t, double x11, double x12, double x21, double x22) {
  Eigen::Matrix2d g;
  g << 2.0 + 0.1 * std::cos(t), 2.0 + 0.1 * std::cos(x11 * x21),  //
      2.0 + 0.1 * std::sin(x12 * x22), 3.0 + 0.1 * std::sin(t);
  return g;
}

}  // namespace

bool PaperMimo2Plant::InputGain(double t, Eigen::Ref<Eigen::MatrixXd> g) {
  assert(g.rows() == 2 && g.cols() == 2);
  g = MimoGain(t, x1_[0], x1_[1], x2_[0], x2_[1]);
  return true;
}

void PaperMimo2Plant::Acceleration(double t, const Eigen::Vector2d& x1, const Eigen::Vector2d& x2,
                                   const Eigen::Vector2d& u_a, Disturbance* disturbance,
                                   Eigen::Vector2d& out) const {
  // Paper notation: x1 = [x11, x12], x2 = [x21, x22].
  const double x11 = x1[0], x12 = x1[1], x21 = x2[0], x22 = x2[1];
  const double f1 = 0.5 * x21 * std::sin(x11);
  const double f2 = 0.6 * x22 * std::tanh(x21);
  const Eigen::Matrix2d g = MimoGain(t, x11, x12, x21, x22);
  Eigen::Vector2d d = Eigen::Vector2d::Zero();
  if (disturbance != nullptr) disturbance->Evaluate(t, x1, x2, d);
  out[0] = f1 + g(0, 0) * u_a[0] + g(0, 1) * u_a[1] + d[0];
  out[1] = f2 + g(1, 0) * u_a[0] + g(1, 1) * u_a[1] + d[1];
}

void PaperMimo2Plant::Step(double t, double dt, const Eigen::Ref<const Eigen::VectorXd>& u_a,
                           Disturbance* disturbance) {
  assert(u_a.size() == 2);
  // Classic RK4 of x = (x1, x2), ẋ1 = x2, ẋ2 = a(t, x1, x2), u_a held over [t, t + dt].
  const Eigen::Vector2d u(u_a[0], u_a[1]);
  const Eigen::Vector2d p0(x1_[0], x1_[1]);
  const Eigen::Vector2d v0(x2_[0], x2_[1]);
  const double h = dt, h2 = 0.5 * dt;

  Eigen::Vector2d a1, a2, a3, a4;
  Acceleration(t, p0, v0, u, disturbance, a1);
  const Eigen::Vector2d p1 = p0 + h2 * v0, v1 = v0 + h2 * a1;
  Acceleration(t + h2, p1, v1, u, disturbance, a2);
  const Eigen::Vector2d p2 = p0 + h2 * v1, v2 = v0 + h2 * a2;
  Acceleration(t + h2, p2, v2, u, disturbance, a3);
  const Eigen::Vector2d p3 = p0 + h * v2, v3 = v0 + h * a3;
  Acceleration(t + h, p3, v3, u, disturbance, a4);

  const Eigen::Vector2d p = p0 + (h / 6.0) * (v0 + 2.0 * v1 + 2.0 * v2 + v3);
  const Eigen::Vector2d v = v0 + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  x1_[0] = p[0];
  x1_[1] = p[1];
  x2_[0] = v[0];
  x2_[1] = v[1];
}

}  // namespace armbench::scenes
