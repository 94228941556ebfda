#pragma once
// The "core function" φ(·) of (core), in the two forms the paper uses.

#include <Eigen/Core>
#include <string_view>

#include "absl/status/statusor.h"

namespace armbench::controllers {

enum class CoreFunctionKind {
  /// Section V (robot):  φ = ‖Φ‖ + φ*_f + 1 + ½‖q̇‖‖s‖,
  ///   φ*_f = ‖q̇‖² + ‖q̇‖‖q‖ + ‖q̇‖ + ‖q‖ + 1.
  kRobot,
  /// Section IV (MIMO example):  φ = φ1(‖Φ‖ + φ*_f + 1) + ½φ2‖s‖,  φ1 = φ2 = 1,
  ///   φ*_f = ‖x1‖‖x2‖ + ‖x2‖ + 1.
  kMimo,
};

struct CoreFunctionParams {
  CoreFunctionKind kind{CoreFunctionKind::kRobot};
  /// Include the ½‖·‖‖s‖ term that copes with the unknown α̇ (Remark 7). The Song–Huang baseline
  /// (α = I) drops it.
  bool include_s_term{true};
};

/// φ for n = 2, where Φ = λ1·ė (ds). q, dq, s, de: dim m.
double CoreFunction(const CoreFunctionParams& p, double lambda1,
                    const Eigen::Ref<const Eigen::VectorXd>& q,
                    const Eigen::Ref<const Eigen::VectorXd>& dq,
                    const Eigen::Ref<const Eigen::VectorXd>& de,
                    const Eigen::Ref<const Eigen::VectorXd>& s);

/// "robot", "mimo".
std::string_view CoreFunctionName(CoreFunctionKind kind);
absl::StatusOr<CoreFunctionKind> ParseCoreFunctionKind(std::string_view name);

}  // namespace armbench::controllers
