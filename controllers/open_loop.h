#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "controllers/controller.h"

namespace armbench::controllers {

/// open_loop: u_i(t) = expression i (muparser syntax, variables t, q1.., dq1..); empty: zero.
struct OpenLoopParams {
  std::vector<std::string> torques;  ///< one expression per joint, or empty for zero torque
};

/// u(t) = a given profile (one expression per joint, parsed by the caller); the default profile
/// is zero torque on every joint.
class OpenLoop final : public Controller {
 public:
  /// Writes u(t), dim m. Empty: zero torque.
  using Profile = std::function<void(double t, Eigen::Ref<Eigen::VectorXd> u)>;
  static absl::StatusOr<std::unique_ptr<OpenLoop>> Create(int m, Profile profile = {});
  int dof() const override;
  void reset() override;
  void compute(const ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
               std::span<double> states) override;

 private:
  OpenLoop(int m, Profile profile);
  int m_;
  Profile profile_;
};

}  // namespace armbench::controllers
