#include "client/runner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "client/interrupt.h"
#include "client/progress.h"
#include "client/stream_check.h"
#include "client/trajectory_csv.h"
#include "client/trajectory_mat.h"
#include "config/overrides.h"

namespace armbench::client {
namespace {

// The state of one run while its stream is read.
struct LiveRun {
  RunRecord record;
  std::unique_ptr<TrajectoryCsv> csv;
  std::unique_ptr<TrajectoryCsv> tail_csv;  // opened by the first divergence-tail chunk
  std::unique_ptr<TrajectoryMat> mat;       // --export mat: written with the summary
  double done{0};
  std::vector<double> last_u;       // the previous sample's u, for RunRecord::sampled_u_tv
  std::vector<double> last_tail_u;  // the previous tail row's u, for RunRecord::tail_u_tv
  // (t, sampled_u_tv up to it) of the latest regular samples, as many as a divergence tail's
  // window can hold: where the tail starts is known only when it comes.
  std::deque<std::pair<double, double>> recent;
};

const v1::SignalColumn* FindColumn(const v1::SampleChunk& chunk, const char* name) {
  for (const v1::SignalColumn& column : chunk.columns()) {
    if (column.name() == name) return &column;
  }
  return nullptr;
}

// The last simulated time of a chunk, from its "t" column.
double ChunkEndTime(const v1::SampleChunk& chunk) {
  const v1::SignalColumn* t = FindColumn(chunk, "t");
  return t != nullptr && t->values_size() > 0 ? t->values(t->values_size() - 1) : 0.0;
}

// Adds the chunk's Σ‖Δu‖₁ between consecutive rows (the previous chunk's last row, `last_u`,
// included) to `tv`; a difference that is not finite (a blow-up's last row) adds nothing. Calls
// row_done(t, tv) after each row.
template <typename RowDone>
void AddVariation(const v1::SampleChunk& chunk, int m, std::vector<double>& last_u, double& tv,
                  const RowDone& row_done) {
  const v1::SignalColumn* u = FindColumn(chunk, "u");
  const v1::SignalColumn* t = FindColumn(chunk, "t");
  if (u == nullptr || t == nullptr || m <= 0) return;
  for (int k = 0; (k + 1) * m <= u->values_size() && k < t->values_size(); ++k) {
    if (!last_u.empty()) {
      double step = 0;
      for (int i = 0; i < m; ++i) step += std::abs(u->values(k * m + i) - last_u[i]);
      if (std::isfinite(step)) tv += step;
    }
    last_u.assign(u->values().begin() + k * m, u->values().begin() + (k + 1) * m);
    row_done(t->values(k), tv);
  }
}

class StreamState {
 public:
  StreamState(const StreamOptions& options, bool per_label_dirs)
      : options_(options), per_label_dirs_(per_label_dirs) {}

  absl::Status OnHeader(const std::string& label, const v1::RunHeader& header) {
    LiveRun& run = runs_[label];
    order_.push_back(label);
    run.record.label = label.empty() ? ControllerName(header.scenario().controller()) : label;
    run.record.header = header;
    // The server's check before the run (fault profiles outside 0 < ρ ≤ 1): the run goes ahead.
    for (const std::string& warning : header.warnings()) {
      std::fprintf(stderr, "warning: %s: %s\n", run.record.label.c_str(), warning.c_str());
    }
    total_ += header.scenario().options().duration();
    if (!progress_) {
      progress_ = std::make_unique<Progress>(options_.progress, options_.progress_label, total_);
    }
    progress_->SetTotal(total_);
    if (!options_.out_dir.empty()) {
      const std::string path = per_label_dirs_
                                   ? absl::StrCat(options_.out_dir, "/", label, "/trajectory.csv")
                                   : absl::StrCat(options_.out_dir, "/trajectory.csv");
      run.csv = std::make_unique<TrajectoryCsv>();
      if (auto status = run.csv->Open(path, header); !status.ok()) return status;
      run.record.csv_path = path;
      if (options_.export_mat) {
        run.mat = std::make_unique<TrajectoryMat>();
        run.mat->Open((std::filesystem::path(path).parent_path() / "trajectory.mat").string(),
                      header, run.record.label);
      }
    }
    return absl::OkStatus();
  }

  absl::Status OnChunk(const std::string& label, const v1::SampleChunk& chunk) {
    auto found = Live(label, "a chunk");
    if (!found.ok()) return found.status();
    LiveRun& run = **found;
    if (chunk.divergence_tail()) return OnTailChunk(run, chunk);
    if (run.csv) {
      if (auto status = run.csv->Append(chunk); !status.ok()) return status;
      run.record.rows = run.csv->rows();
      if (run.mat) run.mat->Append(chunk);
    }
    const std::size_t recent_limit =
        static_cast<std::size_t>(std::max(0, run.record.header.divergence_tail_steps())) + 2;
    AddVariation(chunk, run.record.header.dof(), run.last_u, run.record.sampled_u_tv,
                 [&run, recent_limit](double t, double tv) {
                   run.recent.emplace_back(t, tv);
                   if (run.recent.size() > recent_limit) run.recent.pop_front();
                 });
    const double done = ChunkEndTime(chunk);
    done_all_ += done - run.done;
    run.done = done;
    if (progress_) progress_->Update(done_all_);
    return absl::OkStatus();
  }

  absl::Status OnSummary(const std::string& label, const v1::RunSummary& summary) {
    auto found = Live(label, "a summary");
    if (!found.ok()) return found.status();
    LiveRun& run = **found;
    run.record.summary = summary;
    run.record.has_summary = true;
    if (run.csv) {
      if (auto status = run.csv->Close(); !status.ok()) return status;
    }
    if (run.tail_csv) {
      if (auto status = run.tail_csv->Close(); !status.ok()) return status;
    }
    if (run.mat) {
      if (auto status = run.mat->Close(summary); !status.ok()) return status;
      run.record.mat_path = run.mat->path();
    }
    const double duration = run.record.header.scenario().options().duration();
    done_all_ += duration - run.done;  // a run that ended early counts as done
    run.done = duration;
    if (progress_) progress_->Update(done_all_);
    return absl::OkStatus();
  }

  /// Closes every run that has no summary yet with one marked cancelled at its last sample, its
  /// stream ended as `end` (`why`: the reason, "" after Ctrl-C).
  absl::Status CloseUnfinished(StreamEnd end, const std::string& why) {
    for (const std::string& label : order_) {
      LiveRun& run = runs_[label];
      if (run.record.has_summary) continue;
      MarkEnded(label, end, why);
      v1::RunSummary& summary = run.record.summary;
      summary.set_reason(v1::END_REASON_CANCELLED);
      summary.set_end_time(run.done);
      summary.set_samples(run.record.rows);
      summary.set_tail_samples(run.record.tail_rows);
      // The steps known done: those up to the last recorded sample.
      const std::int64_t decimation = run.record.header.scenario().options().decimation();
      summary.set_steps(run.record.rows > 0 ? (run.record.rows - 1) * decimation + 1 : 0);
      const std::string kept = absl::StrCat("the samples up to t = ", run.done,
                                            " s are written, metrics are not computed");
      summary.set_detail(end == StreamEnd::kInterrupted
                             ? absl::StrCat("interrupted (Ctrl-C); ", kept)
                             : absl::StrCat("the stream was ", StreamEndName(end), " (", why,
                                            "); ", kept));
      run.record.has_summary = true;
      if (run.csv) {
        if (auto status = run.csv->Close(); !status.ok()) return status;
      }
      if (run.tail_csv) {
        if (auto status = run.tail_csv->Close(); !status.ok()) return status;
      }
      if (run.mat) {
        if (auto status = run.mat->Close(summary, StreamEndName(end), why); !status.ok()) {
          return status;
        }
        run.record.mat_path = run.mat->path();
      }
    }
    return absl::OkStatus();
  }

  /// Says of the run `label`, if it has a header, that its stream ended as `end`.
  void MarkEnded(const std::string& label, StreamEnd end, const std::string& why) {
    const auto it = runs_.find(label);
    if (it == runs_.end()) return;
    it->second.record.stream_end = end;
    it->second.record.stream_error = why;
  }

  std::vector<RunRecord> Finish() {
    if (progress_) progress_->Finish();
    std::vector<RunRecord> records;
    for (const std::string& label : order_) records.push_back(std::move(runs_[label].record));
    return records;
  }

 private:
  // A diverged run's tail: divergence_tail.csv beside its trajectory.csv, same columns. The
  // progress bar has seen the run's end already (the tail adds no simulated time).
  absl::Status OnTailChunk(LiveRun& run, const v1::SampleChunk& chunk) {
    RunRecord& record = run.record;
    bool first = run.last_tail_u.empty();
    AddVariation(chunk, record.header.dof(), run.last_tail_u, record.tail_u_tv,
                 [&run, &record, &first](double t, double) {
                   if (!first) return;
                   first = false;
                   // The regular samples' variation up to the tail's first row.
                   record.tail_start = t;
                   record.sampled_u_tv_before_tail = 0;
                   for (const auto& [sample_t, tv] : run.recent) {
                     if (sample_t <= t) record.sampled_u_tv_before_tail = tv;
                   }
                 });
    if (!run.csv) return absl::OkStatus();
    if (!run.tail_csv) {
      const std::string path =
          (std::filesystem::path(run.record.csv_path).parent_path() / "divergence_tail.csv")
              .string();
      run.tail_csv = std::make_unique<TrajectoryCsv>();
      if (auto status = run.tail_csv->Open(path, run.record.header); !status.ok()) return status;
      run.record.tail_csv_path = path;
    }
    if (auto status = run.tail_csv->Append(chunk); !status.ok()) return status;
    run.record.tail_rows = run.tail_csv->rows();
    if (run.mat) run.mat->AppendTail(chunk);
    return absl::OkStatus();
  }

  // The run a chunk or summary (`what`) belongs to; its header must have come first.
  absl::StatusOr<LiveRun*> Live(const std::string& label, const char* what) {
    auto it = runs_.find(label);
    if (it == runs_.end()) {
      return absl::DataLossError(absl::StrCat(what, " for run '", label, "' before its header"));
    }
    return &it->second;
  }

  const StreamOptions& options_;
  bool per_label_dirs_;
  std::map<std::string, LiveRun> runs_;
  std::vector<std::string> order_;
  std::unique_ptr<Progress> progress_;
  double total_{0}, done_all_{0};
};

// Whether the server streams no samples: the request's summary_only as its `set` entries leave
// it (`--set summary_only=true`), resolved as the server resolves them.
template <typename Request>
bool SummaryOnly(const Request& request) {
  if (request.set_size() == 0) return request.summary_only();
  Request resolved = request;
  return config::ApplySets(&resolved).ok() ? resolved.summary_only() : request.summary_only();
}

// A Simulate stream's messages carry no label (one run); a Compare stream's name their run.
std::string LabelOf(const v1::SimulateResponse&) { return ""; }
std::string LabelOf(const v1::CompareResponse& response) { return response.label(); }

// Reads a Simulate or Compare stream to its end: `start` opens it on the given context. Every
// message is checked before it is recorded; the first that fails the check ends the call.
template <typename Response, typename Start>
absl::StatusOr<StreamOutcome> ReadRuns(Connection& connection, const StreamOptions& options,
                                       StreamCheck check, bool per_label_dirs,
                                       const Start& start) {
  grpc::ClientContext context;
  CancelOnInterrupt cancel_on_interrupt(&context);
  IdleWatchdog idle(&context, connection.idle_timeout());
  auto reader = start(&context);
  StreamState state(options, per_label_dirs);
  Response response;
  absl::Status rejected, local;
  std::string rejected_label;
  while (rejected.ok() && local.ok() && reader->Read(&response)) {
    const std::string label = LabelOf(response);
    switch (response.kind_case()) {
      case Response::kHeader:
        rejected = check.Header(label, response.header());
        if (rejected.ok()) local = state.OnHeader(label, response.header());
        break;
      case Response::kChunk:
        rejected = check.Chunk(label, response.chunk());
        if (rejected.ok()) local = state.OnChunk(label, response.chunk());
        break;
      case Response::kSummary:
        rejected = check.Summary(label, response.summary());
        if (rejected.ok()) local = state.OnSummary(label, response.summary());
        break;
      default: rejected = check.Unknown(); break;
    }
    if (!rejected.ok()) rejected_label = label;
    if (check.AwaitsOnlySummaries()) idle.Suspend();
    idle.Heard();  // the silence starts when the client waits again (its own writes are no part)
  }
  if (!rejected.ok() || !local.ok()) context.TryCancel();
  const grpc::Status status = reader->Finish();
  if (!local.ok()) {
    state.Finish();
    return local;
  }
  StreamOutcome outcome;
  if (Interrupted()) {
    // Ctrl-C: what was recorded stands, each unfinished run with a summary marked cancelled.
    outcome.end = StreamEnd::kInterrupted;
    if (auto s = state.CloseUnfinished(StreamEnd::kInterrupted, ""); !s.ok()) return s;
    outcome.runs = state.Finish();
    return outcome;
  }
  if (rejected.ok() && status.ok()) {
    rejected = check.End();
  } else if (rejected.ok() && idle.fired()) {  // it cancelled the call
    rejected = absl::DataLossError(absl::StrCat(
        "the server sent nothing for ",
        std::chrono::duration<double>(connection.idle_timeout()).count(), " s ", check.Position(),
        " (--idle-timeout)"));
  }
  if (!rejected.ok()) {
    outcome.end = StreamEnd::kRejected;
    outcome.error = rejected;
    state.MarkEnded(rejected_label, StreamEnd::kRejected, std::string(rejected.message()));
  } else if (!status.ok()) {
    outcome.end = StreamEnd::kCutOff;
    outcome.error = RpcError(status, connection.target());
  }
  if (outcome.end != StreamEnd::kComplete) {
    if (auto s = state.CloseUnfinished(outcome.end, std::string(outcome.error.message()));
        !s.ok()) {
      return s;
    }
  }
  outcome.runs = state.Finish();
  return outcome;
}

}  // namespace

std::string ControllerName(const v1::Controller& controller) {
  if (controller.params_case() == v1::Controller::PARAMS_NOT_SET) return "";
  const auto* field = v1::Controller::descriptor()->FindFieldByNumber(controller.params_case());
  return field ? field->name() : "";
}

const char* StreamEndName(StreamEnd end) {
  switch (end) {
    case StreamEnd::kComplete: return "complete";
    case StreamEnd::kInterrupted: return "interrupted";
    case StreamEnd::kCutOff: return "cut off";
    case StreamEnd::kRejected: return "rejected";
  }
  return "";
}

absl::StatusOr<StreamOutcome> RunSimulate(Connection& connection,
                                          const v1::SimulateRequest& request,
                                          const StreamOptions& options) {
  return ReadRuns<v1::SimulateResponse>(
      connection, options, StreamCheck({""}, SummaryOnly(request)), /*per_label_dirs=*/false,
      [&, sent = WithRunContext(request, connection.run_context())](
          grpc::ClientContext* context) { return connection.stub().Simulate(context, sent); });
}

absl::StatusOr<StreamOutcome> RunCompare(Connection& connection,
                                         const v1::CompareRequest& request,
                                         const StreamOptions& options) {
  std::vector<std::string> labels;
  for (const v1::ComparedRun& run : request.runs()) {
    labels.push_back(run.label().empty() ? ControllerName(run.controller()) : run.label());
  }
  return ReadRuns<v1::CompareResponse>(
      connection, options, StreamCheck(std::move(labels), SummaryOnly(request)),
      /*per_label_dirs=*/true,
      [&, sent = WithRunContext(request, connection.run_context())](
          grpc::ClientContext* context) { return connection.stub().Compare(context, sent); });
}

}  // namespace armbench::client
