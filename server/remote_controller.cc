#include "server/remote_controller.h"

#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "base/field_path.h"

namespace armbench::server {

RemoteController::RemoteController(int m, Exchange exchange)
    : m_(m), exchange_(std::move(exchange)) {}

void RemoteController::reset() {
  tick_ = 0;
  status_ = absl::OkStatus();
}

absl::Status RemoteController::CheckAction(std::span<const double> u, int m) {
  if (static_cast<int>(u.size()) != m) {
    return absl::InvalidArgumentError(
        absl::StrCat("u: must have ", m, " values (one per joint), got ", u.size()));
  }
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (absl::Status s = base::Check::Finite(base::FieldPath().Field("u").Index(i), u[i]);
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

void RemoteController::compute(const controllers::ControlInput& in, double /*h*/,
                               Eigen::Ref<Eigen::VectorXd> u, std::span<double> /*states*/) {
  if (!status_.ok()) return;  // the run is ending: hold u
  absl::StatusOr<std::span<const double>> answer = exchange_(tick_, in);
  if (!answer.ok()) {
    status_ = answer.status();
    return;
  }
  if (absl::Status checked = CheckAction(*answer, m_); !checked.ok()) {
    status_ = absl::Status(checked.code(), absl::StrCat(checked.message(), " (tick ", tick_,
                                                        ", t = ", in.t, " s)"));
    return;
  }
  ++tick_;
  u = Eigen::Map<const Eigen::VectorXd>(answer->data(), m_);
}

}  // namespace armbench::server
