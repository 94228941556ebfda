#pragma once
// The closed loop: t → reference → controller (ZOH at the control period) → faults → plant.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "base/field_path.h"
#include "controllers/controller.h"
#include "scenarios/scenario.h"
#include "sim/controllability.h"
#include "sim/divergence.h"
#include "sim/metrics.h"
#include "sim/signals.h"

namespace armbench::sim {

enum class EndReason {
  kCompleted,  ///< ran to the duration
  kDiverged,   ///< non-finite state or control, or |q̇_i| over the bound: see RunResult::detail
  kCancelled,  ///< the caller asked it to stop
};
std::string_view EndReasonName(EndReason reason);  // "completed", "diverged", "cancelled"

/// One recorded sample, valid only during the callback: one pointer per signal of the run
/// (Simulation::signals(), the order of RunSignals()) to that signal's `width` values.
struct SampleView {
  std::span<const double* const> values;
  double t() const { return *values.front(); }
};

/// A diverged run's end at full rate: the physics steps it keeps before the divergence
/// (decimation would hide the blow-up). With its diverging state, a tail has at most
/// kDivergenceTailSteps + 1 samples.
inline constexpr int kDivergenceTailSteps = 1000;

/// Receives the recorded samples in time order.
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  /// Called by Run() before its first sample with the run's signals (valid during the run).
  virtual void OnStart(std::span<const SignalInfo> signals) { (void)signals; }
  /// Return false to cancel the run.
  virtual bool OnSample(const SampleView& sample) = 0;
  /// A diverged run only, after its last regular sample: the divergence tail in time order, at
  /// full rate (spacing dt): the last kDivergenceTailSteps physics steps (every step when the
  /// run took fewer), then the diverging state itself (t = the divergence
  /// time, q and q̇ as the plant holds them, q_ref and e at that t, u, u_a, ρ and the law's
  /// states as last computed). A tail sample's window is its one step: its envelopes equal u and
  /// u_a. The regular samples inside that window appear in it again, at full rate.
  virtual void OnTailSample(const SampleView& sample) { (void)sample; }
  /// Called by Run() once the run has ended, on every end (completed, diverged, cancelled),
  /// after its last sample and tail sample: nothing more comes.
  virtual void OnEnd() {}
};

class Simulation;

/// A sink that keeps every sample, columnar: one vector per signal (per-joint signals
/// row-major: sample k of q is q[k*m .. k*m+m)). Its layout is the run's signal list, taken at
/// OnStart(); a run with the same list appends, a different list starts over. A diverged run's
/// tail samples (OnTailSample) go to separate columns of the same layout (tail_column()).
/// Recording (the non-const methods) is one run's, on its thread. The columns are complete once
/// the run has ended (OnEnd(), or Flush() during the run); the const methods only read, so a
/// finished Trajectory may be read from any number of threads at once.
class Trajectory final : public SampleSink {
 public:
  Trajectory() = default;
  /// Laid out for `sim`'s signals, with room for a completed run's samples (reserved up front,
  /// so that recording allocates nothing).
  explicit Trajectory(const Simulation& sim);

  void OnStart(std::span<const SignalInfo> signals) override;
  bool OnSample(const SampleView& sample) override;
  void OnTailSample(const SampleView& sample) override;
  /// Flush(): the run's last samples into the columns.
  void OnEnd() override;
  /// Moves the samples gathered so far into the columns (a reader during a run calls it first).
  void Flush();
  /// Drops the samples (the tail's too), keeps the storage (a second run into the same buffers
  /// touches no new pages).
  void clear();
  std::int64_t size() const;  ///< samples in the columns
  std::int64_t tail_size() const;  ///< the divergence tail's samples; 0 unless diverged
  const std::vector<SignalInfo>& signals() const { return signals_; }
  /// Column of the signal `name`; null when the run has no such signal.
  const std::vector<double>* column(std::string_view name) const;
  /// The divergence tail's column of the signal `name`; null when the run has no such signal.
  const std::vector<double>* tail_column(std::string_view name) const;

 private:
  /// Samples gathered in a block of kBlockRows, each signal's values consecutive there (its
  /// kBlockRows × width values at slots_[c].block_offset), then appended to the columns one
  /// copy per signal. Appending each sample straight to its ~20 columns stored into ~20 streams
  /// of cold memory at every step, which cost as much as the closed loop's law, reference and
  /// metrics together; the block stays in L1 and each column then takes a run of values.
  static constexpr std::size_t kBlockRows = 64;
  void Layout(std::span<const SignalInfo> signals, std::int64_t reserve);
  std::vector<SignalInfo> signals_;
  // Per signal, what each sample reads, packed (a SignalInfo spans several cache lines): where
  // the signal's values start in the block and their count per sample.
  struct Slot {
    std::size_t block_offset;  // kBlockRows × the widths of the signals before it
    std::size_t width;
  };
  std::vector<Slot> slots_;
  std::vector<std::vector<double>> columns_;
  std::vector<std::vector<double>> tail_columns_;
  std::vector<double> block_;  // kBlockRows samples, signal by signal
  std::size_t block_rows_{0};
};

struct RunResult {
  EndReason reason{EndReason::kCompleted};
  /// Why a run diverged: the signal, its value, the bound and the time
  /// ("dq2 = 1.3e+03 rad/s over the bound 1e+03 at t = 0.4213 s"); empty otherwise.
  std::string detail;
  std::string diverged_signal;  ///< "dq2", "u1", "zeta", … ; empty unless diverged
  double end_time{0.0};         ///< simulated time reached [s]
  std::int64_t steps{0};        ///< physics steps taken
  std::int64_t samples{0};      ///< samples recorded
  /// Divergence tail samples given to the sink after the regular ones (SampleSink::OnTailSample;
  /// at most kDivergenceTailSteps + 1); 0 unless diverged with a sink.
  std::int64_t tail_samples{0};
  double fault_time{0.0};       ///< first fault time used by the metrics (+Inf: none) [s]
  Metrics metrics;
  double wall_time_s{0.0};
  /// Why it diverged (kNone unless diverged or when nothing was recognised); the reason's text
  /// is at the end of `detail`.
  DivergenceCause cause{DivergenceCause::kNone};
  /// Assumption 4 along the run (measured only when options.controllability.alpha is not off).
  ControllabilityResult controllability;
};

/// A validated, ready-to-run closed loop. Not thread-safe; one per thread. Run() may be called
/// again: it resets every state first, and the same scenario gives the same bits.
class Simulation {
 public:
  /// Validates the whole scenario; errors name the field and the bound
  /// ("options.control_period: must be a multiple of dt = 0.0001, got 0.00015"). The
  /// controller's fields are named under `controller_path` (a compared run's is
  /// "runs[i].controller"). The pre-run check of the fault profiles (CheckRhoProfiles) grows
  /// with the run's length; it polls `cancelled` and ends with CANCELLED when it says so.
  static absl::StatusOr<std::unique_ptr<Simulation>> Create(
      const scenarios::Scenario& scenario,
      const base::FieldPath& controller_path = base::FieldPath().Field("controller"),
      const std::function<bool()>& cancelled = {});
  /// The same loop around an externally supplied law (dim dof(); e.g. one that runs in a
  /// client): `controller` replaces the scenario's controller, which is then not built.
  static absl::StatusOr<std::unique_ptr<Simulation>> Create(
      const scenarios::Scenario& scenario, std::unique_ptr<controllers::Controller> controller,
      const std::function<bool()>& cancelled = {});
  ~Simulation();

  int dof() const;
  const scenarios::Scenario& scenario() const;
  /// What every sample records: the loop's signals, λ*_m and λ*_M when Assumption 4 is
  /// measured, then the controller's (RunSignals()).
  const std::vector<SignalInfo>& signals() const;
  /// The metrics a run reports, in Metrics::Named() order, with units for this plant.
  const std::vector<MetricInfo>& metrics() const;
  std::int64_t total_steps() const;      ///< N = round(duration / dt)
  std::int64_t expected_samples() const; ///< samples of a completed run: ceil(N / decimation)
  /// What the check before the run found (fault profiles outside 0 < ρ ≤ 1, …); the run still
  /// goes ahead. One line each, naming the field.
  const std::vector<std::string>& warnings() const;

  /// Runs from t = 0. Samples at steps k = 0, d, 2d, … < N (decimation d) go to `sink` (may be
  /// null); a diverged run then gives it its divergence tail (SampleSink::OnTailSample; with
  /// d > 1 a ring of the last kDivergenceTailSteps steps is kept while recording,
  /// allocated once). `cancelled` (may be empty) is polled every `poll_steps` physics steps.
  RunResult Run(SampleSink* sink, const std::function<bool()>& cancelled = {},
                int poll_steps = 1000);

  /// Run() in pieces, for a law that answers from outside the loop (a client's, on the
  /// server's threads): Begin(), then Advance() until it says kEnded, then Finish() for the
  /// result. The same scenario gives the same bits as Run().
  void Begin(SampleSink* sink, std::function<bool()> cancelled = {}, int poll_steps = 1000);
  enum class Progress {
    kEnded,         ///< the run is over (any reason): Finish() is next
    kAwaitingLaw,   ///< stopped at a control tick whose law is not ready(): see awaited_input()
    kStepsTaken,    ///< max_steps steps were taken
  };
  /// Steps on from where the run is, at most `max_steps` physics steps. With `pause_for_law`,
  /// stops at a control tick where the law is not ready() (controllers::Controller::ready),
  /// before its compute: the next Advance() computes it there first.
  Progress Advance(std::int64_t max_steps, bool pause_for_law = true);
  /// The law's input at the tick where Advance() stopped with kAwaitingLaw (views the loop's
  /// buffers: valid until the next Advance()).
  controllers::ControlInput awaited_input() const;
  /// The begun run's result, after its samples' end (SampleSink::OnEnd). Advance() must have
  /// said kEnded.
  RunResult Finish();

 private:
  struct Impl;
  struct Running;
  explicit Simulation(std::unique_ptr<Impl> impl);
  /// Both Create()s: `supplied` (may be null) replaces the scenario's controller.
  static absl::StatusOr<std::unique_ptr<Simulation>> Build(
      const scenarios::Scenario& scenario, const base::FieldPath& controller_path,
      std::unique_ptr<controllers::Controller> supplied, const std::function<bool()>& cancelled);
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<Running> running_;  // between Begin() and Finish()
};

}  // namespace armbench::sim
