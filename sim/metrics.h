#pragma once
// Tracking and effort metrics, accumulated online at every physics step (so they do not depend
// on the output decimation).

#include <Eigen/Core>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

namespace armbench::sim {

/// The metrics of a run; names are the API (CLI, server, suites). nullopt = undefined for this
/// run (no fault, never settled, no adaptive state).
struct Metrics {
  std::optional<double> rms_e;              ///< RMS of ‖e‖ [rad]
  std::optional<double> rms_e_pre_fault;    ///< … over [0, t_fault) [rad]
  std::optional<double> rms_e_post_fault;   ///< … over [t_fault, T] [rad]
  std::optional<double> max_abs_e_tail;     ///< max |e_i| over the last 25% of the run [rad]
  std::optional<double> iae;                ///< ∫ Σ|e_i| dt [rad·s]
  std::optional<double> ise;                ///< ∫ ‖e‖² dt [rad²·s]
  std::optional<double> max_abs_u;          ///< max |u_i| [N·m]
  std::optional<double> u_energy;           ///< ∫ ‖u‖² dt [N²·m²·s]
  std::optional<double> u_tv_rate;          ///< Σ‖Δu‖₁ per second over control updates [N·m/s]
  std::optional<double> post_fault_peak_e;  ///< max ‖e‖ after t_fault [rad]
  std::optional<double> settling_time;      ///< from start: ‖e‖ stays under the band after it [s]
  std::optional<double> recovery_time;      ///< from t_fault: the same, measured from t_fault [s]
  std::optional<double> max_zeta;
  std::optional<double> max_theta_hat;
  std::optional<double> final_zeta;
  std::optional<double> final_theta_hat;

  /// Every metric by its API name, in the order above.
  std::vector<std::pair<std::string_view, std::optional<double>>> Named() const;
  /// Resets every metric that is not finite (a sum that overflowed): undefined, not inf.
  void DropNonFinite();
};

/// Online accumulator. Add() once per physics step with the state at that step's start.
class MetricsAccumulator {
 public:
  /// dt: physics step; duration: run length T; fault_time: first fault (+Inf: none);
  /// band: the settling band on ‖e‖; m: dimension.
  MetricsAccumulator(int m, double dt, double duration, double fault_time, double band);

  /// e, u: dim m. new_control: u was recomputed at this step (for u_tv_rate). zeta / theta_hat
  /// NaN when the law has none.
  void Add(double t, const Eigen::Ref<const Eigen::VectorXd>& e,
           const Eigen::Ref<const Eigen::VectorXd>& u, bool new_control, double zeta,
           double theta_hat);

  /// The metrics over what was added up to end_time (a diverged or cancelled run is summarised
  /// up to where it stopped).
  Metrics Finish(double end_time) const;

 private:
  double dt_, fault_time_, band_, tail_start_;
  long long n_{0}, n_pre_{0}, n_post_{0};
  double sum_e2_{0}, sum_e2_pre_{0}, sum_e2_post_{0}, sum_abs_e_{0};
  double max_abs_e_tail_{0}, max_abs_u_{0}, sum_u2_{0}, tv_{0}, post_peak_{0};
  double last_outside_{-1.0}, last_outside_post_{-1.0};
  bool has_tail_{false};
  bool has_zeta_{false}, has_theta_{false};
  double max_zeta_{0}, max_theta_{0}, final_zeta_{0}, final_theta_{0};
  bool has_prev_u_{false};
  Eigen::VectorXd prev_u_;
};

}  // namespace armbench::sim
