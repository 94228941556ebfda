#pragma once
// Drives a Simulate or Compare stream: records each run's header and summary, writes each run's
// samples to its trajectory.csv as the chunks arrive, and draws the progress bar.

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "client/connection.h"

namespace armbench::client {

/// One run of a stream.
struct RunRecord {
  std::string label;        ///< the controller name for Simulate, the Compare label otherwise
  v1::RunHeader header;
  v1::RunSummary summary;
  bool has_summary{false};
  std::string csv_path;     ///< empty when no samples were written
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
};

struct StreamOptions {
  /// Where trajectory.csv goes: `out_dir`/trajectory.csv for Simulate,
  /// `out_dir`/<label>/trajectory.csv for Compare. Empty: no CSV (and summary_only requests).
  std::string out_dir;
  bool progress{false};       ///< draw the progress bar (the caller checks the terminal)
  std::string progress_label;
};

/// The controller's name in a Controller message ("proposed"), "" when unset.
std::string ControllerName(const v1::Controller& controller);

/// The lower-case name of an end reason ("completed", "diverged", "cancelled").
std::string EndReasonName(v1::EndReason reason);

absl::StatusOr<std::vector<RunRecord>> RunSimulate(Connection& connection,
                                                   const v1::SimulateRequest& request,
                                                   const StreamOptions& options);

absl::StatusOr<std::vector<RunRecord>> RunCompare(Connection& connection,
                                                  const v1::CompareRequest& request,
                                                  const StreamOptions& options);

}  // namespace armbench::client
