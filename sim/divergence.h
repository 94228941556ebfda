#pragma once
// Why a run diverged: evidence gathered along the run at every control tick (cheap: a few norms
// into a ring of time buckets covering the last second) and a diagnosis from it when the run
// ends as diverged. The causes told apart, in the order they are tested:
//   reversed polarity  a law that assumes b = +1 (no Nussbaum gain) run with b = −1;
//   assumption         Assumption 4 fails before the divergence (ρ_i ≤ 0 found by the pre-run
//                      check, or the measured margin ≤ 0 in the last second);
//   saturation         u_a pinned at its limit for most of the last second (ζ winding up);
//   nussbaum lobe      ħ(ζ) has the wrong sign for the direction b, its next right-signed lobe
//                      is out of the discrete loop's reach;
//   step / hold        the discrete loop gain Γ = h·(‖u‖/‖s‖)·‖g·ρ‖₂ past 2, the bound of an
//                      explicit step of length h (h = dt: the step; h > dt: the control period).

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <array>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "controllers/state_info.h"
#include "scenes/plant.h"
#include "sim/controllability.h"

namespace armbench::sim {

enum class DivergenceCause {
  kNone,              ///< not diverged, or nothing recognised
  kReversedPolarity,  ///< known-direction law, b = −1
  kAssumption,        ///< Assumption 4 fails (ρ ≤ 0, or the measured margin ≤ 0)
  kSaturation,        ///< u_a pinned at the limit (wind-up)
  kNussbaumLobe,      ///< ħ(ζ) in a wrong-sign lobe, the next right-signed one out of reach
  kStep,              ///< Γ past 2 with h = dt: the physics step
  kHold,              ///< Γ past 2 with h > dt: the control period (ZOH)
};
std::string_view DivergenceCauseName(DivergenceCause cause);  // "step", "hold", …

/// The explicit step's stability bound on Γ = h·K·‖gρ‖₂ (|1 − Γ| < 1).
inline constexpr double kLoopGainBound = 2.0;

/// The static facts a diagnosis needs.
struct DivergenceSetting {
  double dt{0};
  double control_period{0};
  double polarity{1};
  bool known_direction{false};  ///< the law assumes b = +1 (no Nussbaum gain)
  std::string controller;       ///< its name, for the message
  Eigen::VectorXd saturation;   ///< limits, or empty
  std::string input_unit;       ///< the plant's unit of u_a ("N·m"; empty: dimensionless)
  std::vector<RhoViolation> rho_violations;  ///< from the pre-run check
};

struct Diagnosis {
  DivergenceCause cause{DivergenceCause::kNone};
  std::string text;  ///< "what was seen: cause; what would help"
  bool smaller_dt_may_help{false};
};

/// Not thread-safe; Reset() before each run; OnControl() never allocates.
///
/// The law's evidence is read from its own declaration (Controller::states()) by role, not by
/// name: its sliding variable s (per joint) for the loop gain, its Nussbaum argument ζ and gain
/// ħ (scalars) for the lobe. A law that declares none of them (pd, a client's law) gets no loop
/// gain and no Nussbaum evidence, and its diagnosis prints no ζ or ħ.
class DivergenceWatch {
 public:
  /// states: the law's declaration; the buffers given to OnControl() and Explain() hold
  /// StatesWidth(states, m) values in its order.
  DivergenceWatch(int m, DivergenceSetting setting,
                  std::span<const controllers::StateInfo> states = {});
  void Reset();
  /// At a control tick t, after the faults: e, u, u_a, ρ (dim m) and the law's signals at t
  /// (`law_states`); margin of Assumption 4 when measured (else NaN). `plant` gives g at the
  /// start of each bucket.
  void OnControl(double t, const Eigen::VectorXd& e, const Eigen::VectorXd& u,
                 const Eigen::VectorXd& u_a, const Eigen::VectorXd& rho,
                 std::span<const double> law_states, double margin, scenes::Plant& plant);
  /// The cause of a divergence at t_end; `last_states` are the law's signals at the last control
  /// update (ζ and ħ are printed from them, once, for laws that declare them).
  Diagnosis Explain(double t_end, std::span<const double> last_states) const;
  const DivergenceSetting& setting() const { return setting_; }

 private:
  static constexpr int kBuckets = 50;
  static constexpr double kWindow = 1.0;  // [s]
  struct Bucket {
    long long index{-1};  // floor(t / bucket length); −1: empty
    long long ticks{0}, saturated{0}, margin_failing{0};
    double t_first{0}, t_last{0};
    double zeta_first{0}, zeta_last{0}, hbar_last{0};
    double s_first{0}, s_last{0};  // ‖s‖, or ‖e‖ for a law without s
    double gain_max{0}, gain_last{0};
    double margin_min{0};
    double pinned_limit{0};
  };
  struct Window;  // the aggregate over the buckets of the last second
  Window Aggregate(double t_end) const;
  // The largest Γ over the buckets of the second before t.
  double GainMaxBefore(double t) const;

  // The declared signal's value in `states` (NaN when the law declares no such signal).
  static double At(std::span<const double> states, int offset);

  int m_;
  DivergenceSetting setting_;
  // Offsets of the law's s (m values), ζ and ħ in its signals; −1: not declared.
  int s_at_{-1}, zeta_at_{-1}, hbar_at_{-1};
  double bucket_length_;
  std::array<Bucket, kBuckets> buckets_{};
  double gain_norm_{std::numeric_limits<double>::quiet_NaN()};  // ‖g·ρ‖₂ of this bucket
  Eigen::MatrixXd g_, grho_, gram_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver_;
  double t_last_{0};
  // The last time b·ħ(ζ) turned from stabilising (< 0) to the wrong sign (> 0): ζ left a lobe.
  bool wrong_sign_{false}, seen_sign_{false};
  double flip_time_{-1}, flip_zeta_{0}, gain_before_flip_{0};
};

}  // namespace armbench::sim
