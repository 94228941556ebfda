#pragma once
// Drives a Simulate or Compare stream: checks every message (client/stream_check.h), records each
// run's header and summary, writes each run's samples to its trajectory.csv as the chunks arrive,
// and draws the progress bar. Whatever arrived is kept on every end path: a run the stream did not
// finish gets a summary of the client's, marked cancelled, that says why.

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "client/connection.h"
#include "config/translate.h"

namespace armbench::client {

/// How the stream of a run ended, as summary.json's `stream` says: complete (its summary came
/// and every check held), interrupted (Ctrl-C), cut off (the call failed before its summary:
/// the server went away, cancelled the call or ran out of time) or rejected (the server sent
/// something the stream's contract forbids, or nothing for --idle-timeout).
enum class StreamEnd { kComplete, kInterrupted, kCutOff, kRejected };

/// "complete", "interrupted", "cut off", "rejected".
const char* StreamEndName(StreamEnd end);

/// One run of a stream.
struct RunRecord {
  std::string label;        ///< the controller name for Simulate, the Compare label otherwise
  v1::RunHeader header;
  v1::RunSummary summary;
  bool has_summary{false};
  std::string csv_path;     ///< empty when no samples were written
  std::string mat_path;     ///< trajectory.mat beside it (--export mat); empty when none
  std::int64_t rows{0};     ///< CSV rows written
  /// Σ_k ‖u(t_k+1) − u(t_k)‖₁ over the streamed samples: what the written samples show of the
  /// total variation the full-rate `u_tv_rate` metric measures (decimation hides the rest).
  double sampled_u_tv{0};
  /// The same sum over the regular samples up to the divergence tail's first row, and over the
  /// tail's rows (every step, so what the full-rate metric counts in that window); zero when no
  /// tail came. tail_start: the time of the tail's first row.
  double sampled_u_tv_before_tail{0};
  double tail_u_tv{0};
  double tail_start{0};
  /// divergence_tail.csv beside trajectory.csv: a diverged run's last steps at full rate and its
  /// diverging state (the chunks with divergence_tail set); empty when none came.
  std::string tail_csv_path;
  std::int64_t tail_rows{0};
  /// How its stream ended; not kComplete: `summary` is the client's (cancelled, at the last
  /// sample that arrived, no metrics) unless the server's came before the end, and
  /// `stream_error` says why.
  StreamEnd stream_end{StreamEnd::kComplete};
  std::string stream_error;
};

/// What a stream delivered: every run whose header arrived (and passed the checks), with what
/// arrived of it, and how the stream ended.
struct StreamOutcome {
  std::vector<RunRecord> runs;
  /// kComplete: every run's summary came (or, after Ctrl-C, kInterrupted: what came is kept).
  /// kCutOff or kRejected: `error` says why (the call's own error, or DATA_LOSS "the server
  /// sent …") and is the command's failure.
  StreamEnd end{StreamEnd::kComplete};
  absl::Status error;
};

struct StreamOptions {
  /// Where trajectory.csv goes: `out_dir`/trajectory.csv for Simulate,
  /// `out_dir`/<label>/trajectory.csv for Compare. Empty: no CSV (and summary_only requests).
  std::string out_dir;
  bool export_mat{false};     ///< also trajectory.mat beside each trajectory.csv (--export mat)
  bool progress{false};       ///< draw the progress bar (the caller checks the terminal)
  std::string progress_label;
};

/// The controller's name in a Controller message ("proposed"), "" when unset.
std::string ControllerName(const v1::Controller& controller);

using config::EndReasonName;  // "completed", "diverged", "cancelled"

/// The stream of `request` to its end. An error only when the client itself fails (a file it
/// cannot write); the server's failures are the outcome's. A stream that sends nothing for
/// connection.idle_timeout() is rejected, except while a summary-only request's runs compute
/// (after every header: the server sends nothing until each summary).
absl::StatusOr<StreamOutcome> RunSimulate(Connection& connection,
                                          const v1::SimulateRequest& request,
                                          const StreamOptions& options);

absl::StatusOr<StreamOutcome> RunCompare(Connection& connection,
                                         const v1::CompareRequest& request,
                                         const StreamOptions& options);

}  // namespace armbench::client
