#pragma once
// Tracking and effort metrics, accumulated online at every physics step (so they do not depend
// on the output decimation), and the metric table that names, documents and gives the unit of
// each. The server publishes the resolved table in every RunHeader (MetricInfo); the CLI's
// tables, units and best-marking read it from there.

#include <Eigen/Core>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "controllers/state_info.h"
#include "scenes/plant.h"

namespace armbench::sim {

/// The metrics of a run; names are the API (CLI, server, suites). nullopt = undefined for this
/// run (no fault, never settled, no adaptive state).
struct Metrics {
  // The closed loop's metrics: one row of kMetricTable each.
  std::optional<double> rms_e;
  std::optional<double> rms_e_pre_fault;
  std::optional<double> rms_e_post_fault;
  std::optional<double> max_abs_e_tail;
  std::optional<double> iae;
  std::optional<double> ise;
  std::optional<double> max_abs_u;
  std::optional<double> u_energy;
  std::optional<double> u_tv_rate;
  std::optional<double> post_fault_peak_e;
  std::optional<double> settling_time;
  std::optional<double> recovery_time;
  std::optional<double> max_abs_ua;
  std::optional<double> ua_energy;
  std::optional<double> ua_tv_rate;
  std::optional<double> saturated_fraction;
  // Assumption 4 along the run (sim/controllability.h): set from RunResult::controllability when
  // options.controllability.alpha is on, absent otherwise.
  std::optional<double> controllability_min_margin;
  std::optional<double> controllability_fail_fraction;
  std::optional<double> controllability_first_violation_time;
  std::optional<double> controllability_last_violation_time;
  std::optional<double> controllability_lambda_min;
  std::optional<double> controllability_lambda_max;
  std::optional<double> alpha_min_eigenvalue;
  std::optional<double> alpha_first_not_positive_time;
  /// The metrics of the controller's adaptive states (max_<state> of each, then final_<state> of
  /// each, as RunMetrics() lists them).
  std::vector<std::pair<std::string, std::optional<double>>> states;

  /// Every metric by its API name: kMetricTable's order, then `states`. The names view `states`:
  /// not callable on a temporary, whose names would dangle (found by the sanitizer pass).
  std::vector<std::pair<std::string_view, std::optional<double>>> Named() const&;
  std::vector<std::pair<std::string_view, std::optional<double>>> Named() const&& = delete;
  /// The metric called `name`; nullopt when undefined or unknown.
  std::optional<double> Find(std::string_view name) const;
};

/// A row of the metric table. Windows: a run covers [0, t_end) (t_end = duration unless it
/// diverged or was cancelled); sums run over every physics step k of length dt.
struct MetricSpec {
  std::string_view name;
  std::optional<double> Metrics::*value;
  controllers::Dimension unit;
  bool lower_is_better;
  std::string_view definition;  ///< formula, norm and window, one line
};

// clang-format off
inline constexpr MetricSpec kMetricTable[] = {
    {"rms_e", &Metrics::rms_e, {.position = 1}, true,
     "sqrt(mean over the steps of ‖e‖₂²), window [0, t_end)"},
    {"rms_e_pre_fault", &Metrics::rms_e_pre_fault, {.position = 1}, true,
     "sqrt(mean over the steps of ‖e‖₂²), window [0, t_fault)"},
    {"rms_e_post_fault", &Metrics::rms_e_post_fault, {.position = 1}, true,
     "sqrt(mean over the steps of ‖e‖₂²), window [t_fault, t_end)"},
    {"max_abs_e_tail", &Metrics::max_abs_e_tail, {.position = 1}, true,
     "max over the steps of max_i |e_i| (‖e‖∞), window [0.75·duration, t_end)"},
    {"iae", &Metrics::iae, {.position = 1, .time = 1}, true,
     "Σ_k ‖e‖₁·dt (‖e‖₁ = Σ_i |e_i|), window [0, t_end)"},
    {"ise", &Metrics::ise, {.position = 2, .time = 1}, true,
     "Σ_k ‖e‖₂²·dt, window [0, t_end)"},
    {"max_abs_u", &Metrics::max_abs_u, {.input = 1}, true,
     "max over the steps of max_i |u_i| (‖u‖∞ of the commanded u), window [0, t_end)"},
    {"u_energy", &Metrics::u_energy, {.input = 2, .time = 1}, true,
     "Σ_k ‖u‖₂²·dt of the commanded u, window [0, t_end)"},
    {"u_tv_rate", &Metrics::u_tv_rate, {.input = 1, .time = -1}, true,
     "Σ over control updates of ‖u_j − u_j−1‖₁, divided by t_end; window [0, t_end)"},
    {"post_fault_peak_e", &Metrics::post_fault_peak_e, {.position = 1}, true,
     "max over the steps of ‖e‖₂, window [t_fault, t_end)"},
    {"settling_time", &Metrics::settling_time, {.time = 1}, true,
     "time from 0 after which ‖e‖₂ stays below options.settle_band until t_end"},
    {"recovery_time", &Metrics::recovery_time, {.time = 1}, true,
     "time from t_fault after which ‖e‖₂ stays below options.settle_band until t_end"},
    // What the actuators applied: u_a = sat(b·ρ(t)·u + ε(t)), the plant's input.
    {"max_abs_ua", &Metrics::max_abs_ua, {.input = 1}, true,
     "max over the steps of max_i |u_a,i| (‖u_a‖∞ of the applied u_a), window [0, t_end)"},
    {"ua_energy", &Metrics::ua_energy, {.input = 2, .time = 1}, true,
     "Σ_k ‖u_a‖₂²·dt of the applied u_a, window [0, t_end)"},
    {"ua_tv_rate", &Metrics::ua_tv_rate, {.input = 1, .time = -1}, true,
     "Σ over the steps of ‖u_a,k − u_a,k−1‖₁, divided by t_end; window [0, t_end)"},
    {"saturated_fraction", &Metrics::saturated_fraction, {}, true,
     "fraction of the steps at which some |u_a,i| is at its limit faults.saturation_limits[i], "
     "window [0, t_end); absent without limits"},
    // Assumption 4 (controllability) at the control ticks, only with options.controllability.
    // The eigenvalues are those of αGρ + ρGᵀα (G = b·g, g = M⁻¹(q) for an arm): their unit is
    // that of α·g (none for α = M(q) and for the MIMO plant), so no unit is claimed for them.
    {"controllability_min_margin", &Metrics::controllability_min_margin, {}, false,
     "min over the control ticks of the margin of αGρ + ρGᵀα (λ*_m(t), or −λ*_M(t) when it "
     "started negative definite; > 0 where Assumption 4 holds), window [0, t_end)"},
    {"controllability_fail_fraction", &Metrics::controllability_fail_fraction, {}, true,
     "fraction of the control ticks with margin ≤ 0 (Assumption 4 fails), window [0, t_end)"},
    {"controllability_first_violation_time", &Metrics::controllability_first_violation_time,
     {.time = 1}, false,
     "first control tick with margin ≤ 0, window [0, t_end); absent when Assumption 4 holds "
     "throughout"},
    {"controllability_last_violation_time", &Metrics::controllability_last_violation_time,
     {.time = 1}, false,
     "last control tick with margin ≤ 0, window [0, t_end); absent when Assumption 4 holds "
     "throughout"},
    {"controllability_lambda_min", &Metrics::controllability_lambda_min, {}, false,
     "min over the control ticks of λ*_m(t), the smallest eigenvalue of αGρ + ρGᵀα, window "
     "[0, t_end)"},
    {"controllability_lambda_max", &Metrics::controllability_lambda_max, {}, false,
     "max over the control ticks of λ*_M(t), the largest eigenvalue of αGρ + ρGᵀα, window "
     "[0, t_end)"},
    {"alpha_min_eigenvalue", &Metrics::alpha_min_eigenvalue, {}, false,
     "min over the control ticks of the smallest eigenvalue of a given matrix α(q, q̇, t) "
     "(options.controllability.alpha = matrix only), window [0, t_end)"},
    {"alpha_first_not_positive_time", &Metrics::alpha_first_not_positive_time, {.time = 1},
     false,
     "first control tick at which a given matrix α is not positive definite, window "
     "[0, t_end); absent when it is throughout (alpha = matrix only)"},
};
// clang-format on

/// The metrics derived from each adaptive state a controller declares (StateKind::kAdaptive):
/// "max_" + state and "final_" + state, per component for per-joint states (max_theta1, …).
struct StateMetricSpec {
  enum class Reduction { kMax, kLast };
  std::string_view prefix;      ///< "max_"
  Reduction reduction;          ///< over the state's finite values at the control updates
  std::string_view definition;  ///< "max over the control updates of" (the state's doc follows)
};
inline constexpr StateMetricSpec kStateMetricTable[] = {
    {"max_", StateMetricSpec::Reduction::kMax, "max over the control updates in [0, t_end) of"},
    {"final_", StateMetricSpec::Reduction::kLast,
     "value at the last control update before t_end of"},
};

/// One metric of a run, resolved: its unit for the plant, its definition.
struct MetricInfo {
  std::string name;
  std::string unit;  ///< empty when dimensionless
  bool lower_is_better{false};
  std::string definition;
};

/// True for kMetricTable's rows of Assumption 4 (controllability_*, alpha_*): a run has them
/// only when it measures the condition (options.controllability.alpha is not off).
bool IsControllabilityMetric(std::string_view name);

/// The metrics of a run in Metrics::Named() order: kMetricTable (its controllability rows only
/// when `controllability` is measured), then kStateMetricTable for the controller's adaptive
/// states.
std::vector<MetricInfo> RunMetrics(int m, const scenes::PlantUnits& units,
                                   std::span<const controllers::StateInfo> states,
                                   bool controllability = false);

/// Every metric name a run of a registered controller may report, for readers that check names
/// before any run (a suite's expectations): kMetricTable's, then kStateMetricTable's for each
/// adaptive state a registry row declares (a per-joint one as "max_w<i>"). Without duplicates.
std::vector<std::string> KnownMetricNames();
/// True when `name` is one of KnownMetricNames() (a per-joint state's with any index i ≥ 1).
bool IsKnownMetricName(std::string_view name);

/// Online accumulator. Add() once per physics step with the state at that step's start.
class MetricsAccumulator {
 public:
  /// dt: physics step; duration: run length T; fault_time: first fault (+Inf: none);
  /// band: the settling band on ‖e‖; m: dimension; states: the controller's declaration.
  /// saturation_limits: dim m, or empty without saturation.
  MetricsAccumulator(int m, double dt, double duration, double fault_time, double band,
                     std::span<const controllers::StateInfo> states = {},
                     const Eigen::VectorXd& saturation_limits = {});

  /// e, u, u_a: dim m. new_control: u was recomputed at this step (for u_tv_rate and the
  /// states). states: the controller's signals of the last update, StatesWidth(states, m)
  /// values.
  void Add(double t, const Eigen::Ref<const Eigen::VectorXd>& e,
           const Eigen::Ref<const Eigen::VectorXd>& u,
           const Eigen::Ref<const Eigen::VectorXd>& u_a, bool new_control,
           std::span<const double> states = {});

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
  bool has_prev_u_{false};
  Eigen::VectorXd prev_u_;
  double max_abs_ua_{0}, sum_ua2_{0}, tv_ua_{0};
  long long n_saturated_{0};
  Eigen::VectorXd prev_ua_, saturation_;
  // One entry per adaptive component: its offset in the states buffer, its name, max and final
  // (unset until a finite value arrived).
  struct Adaptive {
    int offset;
    std::string name;
    bool seen{false};
    double max{0}, last{0};
  };
  std::vector<Adaptive> adaptive_;
};

}  // namespace armbench::sim
