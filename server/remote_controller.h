#pragma once
// A control law evaluated outside the simulation (by a Control client), as a
// controllers::Controller the closed loop runs like any built-in law.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <span>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "controllers/controller.h"

namespace armbench::server {

/// u = κ(t, q, q̇, q_d, q̇_d, q̈_d) computed remotely: compute() hands the observation to
/// `exchange`, which returns the remote answer, and takes it as u when it has m finite entries.
/// The first failure (the exchange fails, or the answer is refused) is kept in status(); from
/// then on u holds its last accepted value and no more exchanges happen, so the caller's
/// cancellation check ends the run. The law declares no signals of its own (states() is empty:
/// its records have no s, ζ, θ̂ or ħ columns); its adaptive state, if any, lives with the client:
/// reset() has nothing to restore.
class RemoteController final : public controllers::Controller {
 public:
  /// The remote answer for one tick: a view valid until the next call. A non-OK status ends
  /// the run (its message says why, e.g. the client's timeout).
  using Exchange = std::function<absl::StatusOr<std::span<const double>>(
      std::int64_t tick, const controllers::ControlInput& in)>;

  RemoteController(int m, Exchange exchange);

  int dof() const override { return m_; }
  void reset() override;
  void compute(const controllers::ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
               std::span<double> states) override;

  /// OK until the first failure; then why ("u[1]: must be finite, got nan").
  const absl::Status& status() const { return status_; }
  bool failed() const { return !status_.ok(); }
  /// Ticks answered so far.
  std::int64_t ticks() const { return tick_; }

  /// OK when `u` is an acceptable control input of dimension m; else the error naming `u` or
  /// `u[i]` and the bound.
  static absl::Status CheckAction(std::span<const double> u, int m);

 private:
  int m_;
  Exchange exchange_;
  std::int64_t tick_{0};
  absl::Status status_;
};

}  // namespace armbench::server
