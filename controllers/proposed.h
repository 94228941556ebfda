#pragma once

#include <Eigen/Core>
#include <memory>

#include "absl/status/statusor.h"
#include "base/field_path.h"
#include "controllers/controller.h"
#include "controllers/core_function.h"
#include "controllers/nussbaum.h"

namespace armbench::controllers {

/// Robust adaptive fault-tolerant tracking controller of Zhou, Huang & Song (unknown direction):
///   s = λ1·e + ė,  u = ħ(ζ)·η,  η = k·s + θ̂·φ²·s / (φ‖s‖ + ν(t))        (fu2)
///   ζ̇ = σ1·sᵀη,    θ̂̇ = σ2·φ²‖s‖² / (φ‖s‖ + ν(t)),  θ̂(0) ≥ 0             (fa2)
/// Defaults are the robot study of Section V-B (σ2 is not given there: 0.1, the value of the
/// MIMO example, is used).
struct ProposedParams {
  double k{100.0};         ///< robust gain k > 0
  double lambda1{20.0};    ///< filtered-error slope λ1 > 0 [1/s]
  double sigma1{0.1};      ///< Nussbaum adaptation rate σ1 > 0
  double sigma2{0.1};      ///< θ̂ adaptation rate σ2 > 0
  double zeta0{1.0};       ///< ζ(0) ≥ 0 (ħ is defined on [0, ∞), Definition 1)
  double theta_hat0{0.0};  ///< θ̂(0) ≥ 0
  NussbaumParams nussbaum{};
  NuParams nu{};
  CoreFunctionParams core{};
};

/// Every bound above, errors naming the field under `path` ("controller.proposed.k: must be > 0,
/// got -1"; the root path gives "k: …").
absl::Status Validate(const ProposedParams& p, const base::FieldPath& path = {});

class Proposed final : public Controller {
 public:
  /// m: joint count ≥ 1; parameter errors name the fields under `path`.
  static absl::StatusOr<std::unique_ptr<Proposed>> Create(const ProposedParams& p, int m,
                                                          const base::FieldPath& path = {});

  int dof() const override;
  void reset() override;
  /// s (per joint), zeta, theta_hat, hbar.
  /// The law's declaration, the same for every instance (the registry row reads it too).
  static std::span<const StateInfo> DeclaredStates();
  std::span<const StateInfo> states() const override;
  void compute(const ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
               std::span<double> states) override;

 private:
  Proposed(const ProposedParams& p, int m);
  ProposedParams p_;
  int m_;
  double zeta_;
  double theta_hat_;
  Eigen::VectorXd e_, de_;  // scratch, dim m
};

}  // namespace armbench::controllers
