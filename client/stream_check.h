#pragma once
// What the CLI trusts of a run stream (Simulate, Compare): only what it has checked.
// Every message is checked against the header of its run and what came before, before anything
// is written or allocated for it, so a server (or whatever answers at --server) that sends too
// many samples, absurd widths, names that break a CSV or a summary that contradicts the stream
// ends the call with DATA_LOSS "the server sent …" naming what was wrong, and the client keeps
// what arrived. The Python client's armbench/stream_check.py checks the same rules, with the
// same bounds and messages.
//
// The stream's contract (proto/armbench/v1/armbench.proto, RunHeader to RunSummary):
//   - per run, the header first and once, the summary last and once; a Compare run's label one
//     the request asked for;
//   - the header: dof and the signal and metric tables within the bounds below; a scalar
//     signal's width 1, a per-joint one's the dof; names IsSafeName, each once; units without
//     control characters; expected_samples <= total_steps;
//   - each chunk: 1..chunk_samples samples, first_sample where the previous chunk ended (the
//     divergence tail's counting within the tail, after every regular chunk), no sample past
//     expected_samples (the tail: past min(divergence_tail_steps, total_steps) + 1), the
//     header's columns in its order, sample_count × width values each; none when summary_only;
//   - the summary: a known end reason; samples and tail_samples what arrived (summary_only:
//     samples <= expected_samples, no tail); a completed run every expected sample; end_time,
//     wall_time_s, fault_time and every metric finite (the proto promises finite metrics);
//     metric names IsSafeName.
// Sample values are not checked: a diverging run's last samples are not finite by design. A Sweep
// (the study command) gets each result's header and summary checked the same way, and no silence
// bound: a Sweep is silent while its runs compute.

#include <grpcpp/client_context.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::client {

/// The client's bounds on a run's header. A server's own limits are its flags'; these are what
/// this client accepts (the real server's largest run is far inside them).
inline constexpr int kMaxStreamDof = 1024;
inline constexpr int kMaxStreamSignals = 256;
inline constexpr int kMaxStreamMetrics = 1024;
inline constexpr std::size_t kMaxStreamNameBytes = 64;  ///< signal and metric names, units

/// A signal or metric name that a CSV header, a gnuplot script or a JSON key may carry as it is:
/// a letter or '_', then letters, digits and '_', at most kMaxStreamNameBytes. Nothing a
/// spreadsheet reads as a formula (=, +, -, @), no separator, quote or newline.
bool IsSafeName(absl::string_view name);

/// The checks of one stream, message by message. Each returns OK, or DATA_LOSS with a message
/// "the server sent …" that names the run (Compare) and what was wrong; after an error the
/// stream is to be abandoned.
class StreamCheck {
 public:
  /// `labels`: the runs the request asked for (Simulate: one, ""); `summary_only`: the request
  /// asked for no samples.
  StreamCheck(std::vector<std::string> labels, bool summary_only);

  absl::Status Header(const std::string& label, const v1::RunHeader& header);
  absl::Status Chunk(const std::string& label, const v1::SampleChunk& chunk);
  absl::Status Summary(const std::string& label, const v1::RunSummary& summary);
  /// A message that is none of the three (an unset oneof).
  absl::Status Unknown() const;
  /// At the stream's end (the call ended OK): every run asked for sent its header and summary.
  absl::Status End() const;

  /// The checks of one Sweep result, a summary-only run's header and summary in one message:
  /// OK, or DATA_LOSS "the server sent a header of point 3 ("proposed") …". A cancelled run's
  /// (no result: the study retries it) carries no header and passes.
  static absl::Status SweepResult(const v1::SweepResponse& response);

  /// True once a summary-only stream has sent every run's header: the server now computes the
  /// runs and sends nothing until each one's summary, however long that takes.
  bool AwaitsOnlySummaries() const;
  /// Where the stream stands, for a message about its silence: "before any header", "after the
  /// run's header", "after sample 299 of run 'pd'", "after the summary of run 'pd'".
  std::string Position() const;

 private:
  struct Run {
    bool has_header{false};
    bool has_summary{false};
    bool in_tail{false};
    std::vector<std::string> names;
    std::vector<std::int64_t> widths;
    std::int64_t expected{0};
    std::int64_t chunk_samples{0};
    std::int64_t tail_limit{0};
    std::int64_t samples{0};  // regular samples arrived
    std::int64_t tail{0};     // divergence-tail samples arrived
  };
  enum class Last { kNothing, kHeader, kChunk, kSummary };

  absl::StatusOr<Run*> Find(const std::string& label, const char* what);
  absl::Status CheckHeader(const std::string& of, const v1::RunHeader& header) const;
  absl::Status CheckSummary(const std::string& of, const Run& run,
                            const v1::RunSummary& summary) const;

  std::vector<std::string> labels_;
  bool summary_only_;
  std::map<std::string, Run> runs_;
  int headers_{0};
  Last last_{Last::kNothing};
  std::string last_label_;
};

/// Cancels a call in flight when it has sent nothing for `timeout`: a server that sends a
/// header and then nothing must not hold the client forever. Heard() after every message;
/// Suspend() from where silence is expected (a summary-only run computing). A waiting thread
/// wakes at each deadline only (no poll).
class IdleWatchdog {
 public:
  IdleWatchdog(grpc::ClientContext* context, std::chrono::milliseconds timeout);
  ~IdleWatchdog();
  IdleWatchdog(const IdleWatchdog&) = delete;
  IdleWatchdog& operator=(const IdleWatchdog&) = delete;

  void Heard();
  void Suspend();
  /// True once it has cancelled the call.
  bool fired();

 private:
  void Watch();

  grpc::ClientContext* context_;
  const std::chrono::milliseconds timeout_;
  std::mutex mu_;
  std::condition_variable wake_;
  std::chrono::steady_clock::time_point deadline_;
  bool suspended_{false};
  bool stop_{false};
  bool fired_{false};
  std::thread thread_;
};

}  // namespace armbench::client
