#include "controllers/open_loop.h"

#include <utility>

#include "base/check.h"

namespace armbench::controllers {

absl::StatusOr<std::unique_ptr<OpenLoop>> OpenLoop::Create(int m, Profile profile) {
  if (absl::Status st = base::Check::AtLeast(base::FieldPath().Field("m"), m, 1); !st.ok()) {
    return st;
  }
  return std::unique_ptr<OpenLoop>(new OpenLoop(m, std::move(profile)));
}

OpenLoop::OpenLoop(int m, Profile profile) : m_(m), profile_(std::move(profile)) {}

int OpenLoop::dof() const { return m_; }

void OpenLoop::reset() {}

void OpenLoop::compute(const ControlInput& in, double /*h*/, Eigen::Ref<Eigen::VectorXd> u,
                       std::span<double> /*states: none*/) {
  if (profile_) {
    profile_(in.t, u);
  } else {
    u.setZero();
  }
}

}  // namespace armbench::controllers
