#pragma once

#include <Eigen/Core>
#include <memory>

#include "absl/status/statusor.h"
#include "base/field_path.h"
#include "controllers/controller.h"
#include "controllers/core_function.h"
#include "controllers/nussbaum.h"

namespace armbench::controllers {

/// The known-direction form of the proposed law (Remark 12):
///   u = −k·s − θ̂·φ²·s / (φ‖s‖ + ν(t)),  θ̂̇ = σ2·φ²‖s‖² / (φ‖s‖ + ν(t)),  θ̂(0) ≥ 0   (ru2)
/// The same struct, with a constant ν and φ without the ½‖q̇‖‖s‖ term, is the Song–Huang 2016
/// baseline (Remark 7): see SongHuangDefaults() (the song_huang row of controllers/registry.cc).
struct ProposedKnownParams {
  double k{100.0};         ///< robust gain k > 0
  double lambda1{20.0};    ///< filtered-error slope λ1 > 0 [1/s]
  double sigma2{0.1};      ///< θ̂ adaptation rate σ2 > 0
  double theta_hat0{0.0};  ///< θ̂(0) ≥ 0
  NuParams nu{};
  CoreFunctionParams core{};
};

/// Song–Huang 2016 as the paper compares it: (ru2) with ν = 0.5 constant and φ without the
/// ½‖q̇‖‖s‖ term.
ProposedKnownParams SongHuangDefaults();

/// Errors name the field under `path`.
absl::Status Validate(const ProposedKnownParams& p, const base::FieldPath& path = {});

class ProposedKnown final : public Controller {
 public:
  static absl::StatusOr<std::unique_ptr<ProposedKnown>> Create(const ProposedKnownParams& p,
                                                               int m,
                                                               const base::FieldPath& path = {});

  int dof() const override;
  void reset() override;
  /// s (per joint), theta_hat.
  /// The law's declaration, the same for every instance (the registry row reads it too).
  static std::span<const StateInfo> DeclaredStates();
  std::span<const StateInfo> states() const override;
  void compute(const ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
               std::span<double> states) override;

 private:
  ProposedKnown(const ProposedKnownParams& p, int m);
  ProposedKnownParams p_;
  int m_;
  double theta_hat_;
  Eigen::VectorXd e_, de_;
};

}  // namespace armbench::controllers
