#include "controllers/core_function.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "base/check.h"

namespace armbench::controllers {

// (core) with n = 2: ‖Φ‖ = λ1·‖ė‖ (ds). Norms only: no allocation.
double CoreFunction(const CoreFunctionParams& p, double lambda1,
                    const Eigen::Ref<const Eigen::VectorXd>& q,
                    const Eigen::Ref<const Eigen::VectorXd>& dq,
                    const Eigen::Ref<const Eigen::VectorXd>& de,
                    const Eigen::Ref<const Eigen::VectorXd>& s) {
  const double n_phi = std::abs(lambda1) * de.norm();  // ‖Φ‖
  const double nq = q.norm();
  const double ndq = dq.norm();
  switch (p.kind) {
    case CoreFunctionKind::kRobot: {
      // Section V-B: φ = ‖Φ‖ + φ*_f + 1 + ½‖q̇‖‖s‖, φ*_f = ‖q̇‖² + ‖q̇‖‖q‖ + ‖q̇‖ + ‖q‖ + 1.
      const double phi_f = ndq * ndq + ndq * nq + ndq + nq + 1.0;
      double phi = n_phi + phi_f + 1.0;
      if (p.include_s_term) phi += 0.5 * ndq * s.norm();
      return phi;
    }
    case CoreFunctionKind::kMimo: {
      // (core), Section IV-B, φ1 = φ2 = 1: φ = ‖Φ‖ + φ*_f + 1 + ½‖s‖, φ*_f = ‖x1‖‖x2‖ + ‖x2‖ + 1.
      const double phi_f = nq * ndq + ndq + 1.0;
      double phi = n_phi + phi_f + 1.0;
      if (p.include_s_term) phi += 0.5 * s.norm();
      return phi;
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

std::string_view CoreFunctionName(CoreFunctionKind kind) {
  switch (kind) {
    case CoreFunctionKind::kRobot:
      return "robot";
    case CoreFunctionKind::kMimo:
      return "mimo";
  }
  return "unknown";
}

absl::StatusOr<CoreFunctionKind> ParseCoreFunctionKind(std::string_view name) {
  for (CoreFunctionKind k : {CoreFunctionKind::kRobot, CoreFunctionKind::kMimo}) {
    if (name == CoreFunctionName(k)) return k;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown core function \"", base::ToAbsl(name), "\"; known: robot, mimo"));
}

}  // namespace armbench::controllers
