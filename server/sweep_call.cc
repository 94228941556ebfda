// The Sweep RPC: many summary-only runs (a study's points) on the worker pool, each streamed as
// it finishes. All runs are validated before any starts; the call then keeps at most --workers
// of its runs admitted at a time, so a long sweep neither needs a queue slot per run nor shuts
// other calls out for its whole length.

#include <algorithm>
#include <atomic>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "base/field_path.h"
#include "server/service.h"
#include "server/overrides.h"
#include "server/service_call.h"
#include "server/stream_queue.h"
#include "spdlog/spdlog.h"

namespace armbench::server {
namespace {

// The status with `prefix` in front of its field path, unless it is already there.
absl::Status Prefixed(const absl::Status& status, const std::string& prefix) {
  if (absl::StartsWith(status.message(), prefix)) return status;
  return absl::Status(status.code(), absl::StrCat(prefix, status.message()));
}

}  // namespace

struct Service::SweepJob {
  const v1::SweepRun* run{nullptr};  // what is echoed back
  Job job;
};

void Service::RunSweepJob(SweepJob& sweep_job, const Call& call,
                          const std::function<bool()>& cancelled, v1::SweepResponse* out) {
  Job& job = sweep_job.job;
  spdlog::debug("sweep run {} start: point {} variant {} steps={}", job.run_id,
                sweep_job.run->point(), sweep_job.run->variant(), job.sim->total_steps());
  sim::RunResult result;
  if (cancelled()) {
    result.reason = sim::EndReason::kCancelled;
  } else {
    result = job.sim->Run(nullptr, cancelled, kPollSteps);
  }
  if (result.reason == sim::EndReason::kCancelled && result.detail.empty()) {
    result.detail = CancelDetail(call);
  }
  const v1::SweepRun& run = *sweep_job.run;
  out->set_point(run.point());
  out->set_variant(run.variant());
  *out->mutable_coordinates() = run.coordinates();
  out->set_key(run.key());
  *out->mutable_header() = std::move(job.header);
  *out->mutable_summary() = SummaryToProto(result);
  job.sim.reset();  // its memory goes as soon as the run is over, not with the call
  spdlog::debug("sweep run {} end: reason={} steps={} wall={:.3f}s", job.run_id,
                sim::EndReasonName(result.reason), result.steps, result.wall_time_s);
}

grpc::Status Service::Sweep(grpc::ServerContext* context, const v1::SweepRequest* request,
                            grpc::ServerWriter<v1::SweepResponse>* writer) {
  if (draining_) return Unavailable();
  const int n = request->runs_size();
  if (n == 0) return ToGrpc(absl::InvalidArgumentError("runs: must have >= 1 run, got 0"));
  if (n > options_.max_sweep_runs) {
    return ToGrpc(absl::ResourceExhaustedError(
        absl::StrCat("runs: must have <= ", options_.max_sweep_runs,
                     " runs (server limit --max-sweep-runs), got ", n)));
  }
  // Every run validated (and over no limit) before any starts.
  std::vector<SweepJob> jobs(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const v1::SweepRun& run = request->runs(i);
    const base::FieldPath request_path =
        base::FieldPath().Field("runs").Index(static_cast<std::size_t>(i)).Field("request");
    const base::FieldPath controller = request_path.Field("controller");
    const std::string prefix = absl::StrCat(request_path.str(), ".");
    // A study point's overrides travel in its request's `set`, applied as Simulate applies them.
    v1::SimulateRequest r = run.request();
    if (absl::Status s = ApplySets(&r); !s.ok()) return ToGrpc(Prefixed(s, prefix));
    auto resolved =
        ResolveScenario(r.preset(), r.scene(), r.faults(), r.reference(), r.options());
    if (!resolved.ok()) return ToGrpc(Prefixed(resolved.status(), prefix));
    if (absl::Status s = ApplyController(r.controller(), controller, &resolved->scenario);
        !s.ok()) {
      return ToGrpc(Prefixed(s, prefix));
    }
    auto job = MakeJob(*std::move(resolved), run.variant(), controller);
    if (!job.ok()) return ToGrpc(Prefixed(job.status(), prefix));
    jobs[static_cast<std::size_t>(i)].run = &run;
    jobs[static_cast<std::size_t>(i)].job = *std::move(job);
  }

  // Summaries are small: the queue holds every run's, so no run ever waits for the writer.
  StreamQueue<v1::SweepResponse> queue(static_cast<std::size_t>(n), n);
  Call call{context, [&queue] { queue.Close(); }, {}};
  call.runs = absl::StrCat(jobs.front().job.run_id, n > 1 ? absl::StrCat("..", jobs.back().job.run_id) : "");
  const Registration registration(*this, call);
  const std::function<bool()> cancelled = [&] {
    return cancel_all_.load() || queue.closed() || context->IsCancelled();
  };
  std::atomic<int> finished{0};
  const auto task = [&](std::size_t i) -> WorkerPool::Task {
    return [this, &jobs, &queue, &call, &cancelled, &finished, i] {
      v1::SweepResponse response;
      RunSweepJob(jobs[i], call, cancelled, &response);
      queue.Push(std::move(response), [&call] { return call.context->IsCancelled(); });
      ++finished;
      queue.ProducerDone();
    };
  };
  // Admission: the first window all at once, or the call is refused before anything runs.
  const int window = std::min(n, pool_.workers());
  std::vector<WorkerPool::Task> first;
  for (int i = 0; i < window; ++i) first.push_back(task(static_cast<std::size_t>(i)));
  std::vector<std::uint64_t> ids;
  if (!pool_.TrySubmit(std::move(first), &ids)) {
    return ToGrpc(absl::ResourceExhaustedError(
        absl::StrCat("server busy: ", pool_.pending(), " runs admitted (--workers ",
                     pool_.workers(), ", --max-queue ", pool_.max_queue(), "); this sweep needs ",
                     window, " at a time, retry later")));
  }
  spdlog::info("sweep {}: {} runs, {} at a time", call.runs, n, window);
  int next = window;  // the next run to submit
  bool open = true;
  bool given_up = false;  // the runs not submitted were counted done
  v1::SweepResponse message;
  while (true) {
    // Keep `window` runs admitted; when the pool is full (other calls), try again later.
    while (!given_up && next < n && next - finished.load() < window && !cancelled()) {
      std::vector<WorkerPool::Task> one;
      one.push_back(task(static_cast<std::size_t>(next)));
      if (!pool_.TrySubmit(std::move(one), &ids)) break;
      ++next;
    }
    const auto got = queue.Pop(&message, std::chrono::milliseconds(50));
    if (got == StreamQueue<v1::SweepResponse>::PopResult::kFinished) break;
    if (got == StreamQueue<v1::SweepResponse>::PopResult::kMessage) {
      call.write_since = NowNs();
      open = writer->Write(message);
      call.write_since = 0;
      if (!open) queue.Close();
      continue;
    }
    if (!given_up && (cancelled() || !open)) {
      // The runs not started will not: take them back, count the unsubmitted ones done.
      queue.Close();
      queue.ProducerDone(pool_.Withdraw(ids) + (n - next));
      given_up = true;
    }
  }
  pool_.WaitDone(ids);
  spdlog::info("sweep {} end: {} of {} runs finished", call.runs, finished.load(), n);
  if (call.stalled) {
    return ToGrpc(absl::CancelledError(absl::StrCat("cancelled: the client accepted no write for ",
                                                    options_.stall_timeout,
                                                    " s (--stall-timeout)")));
  }
  if (call.aborted) return Unavailable();
  if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
  if (cancel_all_ || given_up) return Unavailable();
  return grpc::Status::OK;
}

}  // namespace armbench::server
