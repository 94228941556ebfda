// Service: admission, the runs on the worker pool, and the stream their messages go out on.

#include <algorithm>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <typeinfo>
#include <utility>

#include "absl/cleanup/cleanup.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/check.h"
#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/sync_stream.h"
#include "server/chunk_sink.h"
#include "server/run_header.h"
#include "server/service.h"
#include "server/service_call.h"
#include "server/stream_queue.h"
#include "sim/simulation.h"
#include "spdlog/spdlog.h"
#include "store/provenance.h"

namespace armbench::server {
namespace {

// Sample bytes that may wait per run between its worker and the stream's writer: enough chunks
// to ride out the writer being descheduled for a few milliseconds without stalling the
// simulation, few enough that a slow reader costs a bounded 2 MiB per run.
constexpr std::int64_t kQueuedBytesPerRun = 2 << 20;
constexpr std::int64_t kMinQueuedPerRun = 2, kMaxQueuedPerRun = 16;
// How often the writer looks at the call's cancellation while it has nothing to write.
constexpr auto kWriterPoll = std::chrono::milliseconds(50);
// A write that has waited this long on the client pauses the call's runs, which then look
// again every kPausedPoll.
constexpr std::int64_t kParkAfterNs = 100'000'000;  // 100 ms
constexpr auto kPausedPoll = std::chrono::milliseconds(20);

// A response of the call's type, tagged with the run's label when the type has one.
template <class Response>
Response Tagged(const std::string& label) {
  Response r;
  if constexpr (std::is_same_v<Response, v1::CompareResponse>) r.set_label(label);
  return r;
}

std::string_view SceneName(const scenarios::Scenario& s) {
  return s.name.empty() ? std::string_view("(inline)") : std::string_view(s.name);
}

std::string RunIds(const std::vector<Service::Job>& jobs) {
  std::string ids;
  for (const Service::Job& job : jobs) absl::StrAppend(&ids, ids.empty() ? "" : ",", job.run_id);
  return ids;
}

}  // namespace

// What a call's runs share with its handler. Owned jointly (shared_ptr) by the handler and every
// task, so no task refers into a handler's stack frame: the handler may leave by any path
// (a return, an exception) while a task is still unwinding.
template <class Response>
struct Service::CallState {
  CallState(std::size_t capacity, std::vector<Job> built, grpc::ServerContext* context)
      : queue(capacity, static_cast<int>(built.size())),
        jobs(std::move(built)),
        call(context, [this] { queue.Close(); }, RunIds(jobs)) {}

  StreamQueue<Response> queue;
  std::vector<Job> jobs;
  Call call;
  std::atomic<bool> client_gone{false};  // the handler saw the call cancelled

  // The first failure inside a run (an exception), for the call's INTERNAL status.
  void Fail(absl::Status what) {
    failure.Set(std::move(what));
    queue.Close();  // the call ends now; the other runs stop within one chunk
  }
  absl::Status Failure() const { return failure.Get(); }

 private:
  FirstFailure failure;
};

std::string Service::NewRunId() { return absl::StrFormat("r%06d", next_run_++); }

std::string Service::CancelDetail(const Call& call) const {
  if (call.stalled) {
    return absl::StrFormat(
        "stalled: the client's HTTP/2 receive window stayed closed for %.1f s "
        "(--stall-timeout %s s)",
        call.stalled_for_s.load(), base::Shortest(options_.stall_timeout));
  }
  if (call.aborted) {
    return "the server is shutting down; the stream did not end after its grace period";
  }
  if (cancel_all_) return "the server is shutting down (--grace-period over)";
  return "";
}

grpc::Status Service::EndStatus(const Call& call, grpc::ServerContextBase* context) const {
  if (call.stalled) {
    return Error(grpc::StatusCode::CANCELLED,
                 absl::StrFormat("cancelled: the client's HTTP/2 receive window stayed "
                                 "closed for %.1f s (--stall-timeout %s s)",
                                 call.stalled_for_s.load(),
                                 base::Shortest(options_.stall_timeout)));
  }
  if (call.aborted) return Unavailable();
  if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
  if (cancel_all_) return Unavailable();
  return grpc::Status::OK;
}

absl::StatusOr<Service::Job> Service::BuildJob(PlannedRun planned, std::string run_id,
                                               const std::function<bool()>& cancelled) {
  auto sim = planned.controller
                 ? sim::Simulation::Create(planned.run.scenario, std::move(planned.controller),
                                           cancelled)
                 : sim::Simulation::Create(planned.run.scenario, planned.controller_path,
                                           cancelled);
  if (!sim.ok()) return sim.status();
  return JobOf(std::move(planned), *std::move(sim), std::move(run_id));
}

std::function<bool()> Service::Stopping(grpc::ServerContext* context) const {
  return [this, context] { return cancel_all_.load() || context->IsCancelled(); };
}

grpc::Status Service::BuildFailure(const absl::Status& status) const {
  if (absl::IsCancelled(status) && cancel_all_) return Unavailable();
  return ToGrpc(status);
}

Service::Job Service::JobOf(PlannedRun planned, std::unique_ptr<sim::Simulation> sim,
                            std::string run_id) {
  Job job;
  job.run_id = run_id.empty() ? NewRunId() : std::move(run_id);
  job.label = std::move(planned.label);
  job.sim = std::move(sim);
  job.chunk_samples =
      ChunkSamplesFor(job.sim->signals(), planned.run.chunk_samples, options_.max_chunk_bytes);
  job.header = BuildRunHeader(job.run_id, *job.sim, job.chunk_samples);
  *job.header.mutable_provenance() =
      store::RunProvenanceOf(job.header.scenario(), absl::Now(), planned.context);
  if (recorder_) job.header.set_stored_run_id(recorder_->StoredRunId(job.run_id));
  job.context = std::move(planned.context);
  return job;
}

template <class Response, class Writer>
grpc::Status Service::AdmitAndStream(grpc::ServerContext* context, Writer* writer,
                                     std::vector<PlannedRun> planned, bool summary_only) {
  // Admission first: a simulation (a Bullet world, compiled expressions) is built only for a
  // run that has its slot, so a busy server refuses in microseconds and a flood of calls costs
  // no more memory than the runs the server can hold.
  const std::string connection = context->peer();
  const int runs = static_cast<int>(planned.size());
  const auto held = connections_.TryTake(connection, runs);
  if (!held) return BusyConnection(connections_, connection, *pool_, runs);
  auto admission = pool_->TryAdmit(runs);
  if (!admission) {
    return Busy(*pool_, absl::StrCat("this call needs ", planned.size()));
  }
  std::vector<Job> jobs;
  jobs.reserve(planned.size());
  for (PlannedRun& p : planned) {
    // A call its client reset (a stream flood opens and resets calls by the thousand) builds
    // nothing: a simulation costs milliseconds of CPU (seconds for the pre-run check of a very
    // long run, which polls the same), and the handler thread it holds is one of a bounded few
    // (--max-handler-threads).
    if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
    auto job = BuildJob(std::move(p), "", Stopping(context));
    if (!job.ok()) return BuildFailure(job.status());  // the admission's slots go back
    jobs.push_back(*std::move(job));
  }
  std::vector<std::uint64_t> ids;
  return Stream<Response>(context, writer, std::move(jobs), summary_only, ids,
                          *std::move(admission));
}

template <class Response>
void Service::RunJob(std::size_t index, CallState<Response>& state, bool summary_only) {
  Job& job = state.jobs[index];
  if (run_hook_) run_hook_(job.run_id);
  const scenarios::Scenario& s = job.sim->scenario();
  spdlog::info("run {} start: preset={} controller={}{} steps={} dt={} samples={}", job.run_id,
               SceneName(s), s.controller.name,
               job.label.empty() ? "" : absl::StrCat(" label=", job.label), job.sim->total_steps(),
               s.options.dt, summary_only ? 0 : job.sim->expected_samples());
  // The client's reset is seen here directly, not only once the writer notices it.
  const std::function<bool()> cancelled = [&] {
    return cancel_all_.load() || state.queue.closed() || state.client_gone.load() ||
           state.call.context->IsCancelled();
  };
  // A push that waits on the client parks the run: its worker and admission slot serve others
  // meanwhile (a client that stops reading must not hold a CPU slot for --stall-timeout).
  const auto push = [&](Response r) {
    bool parked = false;
    const bool pushed = state.queue.Push(std::move(r), [&] {
      if (!parked) parked = pool_->Park();
      return state.client_gone.load();
    });
    if (parked) pool_->Unpark();
    return pushed;
  };
  // A run whose writer has waited on the client for kParkAfter is paused (parked) before it
  // computes more: a client that takes no data gets no CPU, not a full queue's worth of it, and
  // its worker serves the next run. It resumes as soon as the client takes the data.
  const auto pause_while_client_waits = [&] {
    if (state.call.WaitingNs(NowNs()) < kParkAfterNs) return;
    const bool parked = pool_->Park();
    while (state.call.WaitingNs(NowNs()) >= kParkAfterNs && !cancelled()) {
      std::this_thread::sleep_for(kPausedPoll);
    }
    if (parked) pool_->Unpark();
  };
  sim::RunResult result;
  std::vector<v1::SampleChunk> stored_chunks;  // with --store-samples: what the client got
  const bool store_samples = StoresSamples();
  if (cancelled()) {
    result.reason = sim::EndReason::kCancelled;  // cancelled while it waited in the queue
  } else {
    std::int64_t delivered = 0, delivered_tail = 0;  // regular and divergence-tail samples
    ChunkSink sink(
        job.sim->signals(), job.chunk_samples,
        [&](v1::SampleChunk chunk) {
          pause_while_client_waits();
          if (store_samples) stored_chunks.push_back(chunk);
          const std::int64_t n = chunk.sample_count();
          const bool chunk_is_tail = chunk.divergence_tail();
          Response r = Tagged<Response>(job.label);
          *r.mutable_chunk() = std::move(chunk);
          if (!push(std::move(r))) return false;
          (chunk_is_tail ? delivered_tail : delivered) += n;
          return true;
        },
        cancelled);
    result = job.sim->Run(summary_only ? nullptr : &sink, cancelled, kPollSteps);
    if (!summary_only) {
      // Every end path (completed, diverged, cancelled by shutdown) sends what was recorded
      // before the summary, and the summary counts what was sent.
      sink.Flush();
      result.samples = delivered;
      result.tail_samples = delivered_tail;
    }
  }
  if (result.reason == sim::EndReason::kCancelled && result.detail.empty()) {
    // Why, for the summary and the log line (a client's own cancel needs no explanation).
    result.detail = CancelDetail(state.call);
  }
  Response r = Tagged<Response>(job.label);
  *r.mutable_summary() = config::SummaryToProto(result);
  StoreEnded(job.header, job.label, job.context, r.summary(), std::move(stored_chunks));
  push(std::move(r));
  spdlog::info("run {} end: preset={} controller={} reason={} steps={} samples={} wall={:.3f}s{}",
               job.run_id, SceneName(s), s.controller.name,
               sim::EndReasonName(result.reason), result.steps, result.samples,
               result.wall_time_s,
               result.detail.empty() ? "" : absl::StrCat(" (", result.detail, ")"));
}

template <class Response, class Writer>
grpc::Status Service::Stream(grpc::ServerContext* context, Writer* writer, std::vector<Job> jobs,
                             bool summary_only, std::vector<std::uint64_t>& ids,
                             WorkerPool::Admission admission) {
  std::int64_t capacity = 0;
  for (const Job& job : jobs) {
    const std::int64_t bytes = ChunkSink::ChunkBytes(job.sim->signals(), job.chunk_samples);
    capacity += std::clamp(kQueuedBytesPerRun / bytes, kMinQueuedPerRun, kMaxQueuedPerRun);
  }
  const auto state = std::make_shared<CallState<Response>>(static_cast<std::size_t>(capacity),
                                                           std::move(jobs), context);
  const CallRegistry::Registration registration(calls_, state->call);
  std::vector<WorkerPool::Task> tasks;
  for (std::size_t i = 0; i < state->jobs.size(); ++i) {
    tasks.push_back([this, state, i, summary_only] {
      // Whatever happens in the run, its producer slot is given back (the writer waits for it).
      const absl::Cleanup done = [&state] { state->queue.ProducerDone(); };
      absl::Status failure =
          Contained(state->jobs[i].run_id, [&] { RunJob<Response>(i, *state, summary_only); });
      if (!failure.ok()) state->Fail(std::move(failure));
    });
  }
  admission.Submit(std::move(tasks), &ids);
  // On every way out of this frame: the runs that have not started never will, and the frame
  // is left only once every run's worker is free (a call that has ended never still counts
  // against admission).
  absl::Cleanup finish = [&] {
    state->queue.Close();
    state->queue.ProducerDone(pool_->Withdraw(ids));
    pool_->WaitDone(ids);
  };
  // The handler is the stream's only writer: headers first, then what the runs queue. A write
  // in flight is watched for progress by the stall watchdog; a cancelled call's write fails.
  const auto write = [&](const Response& r) {
    state->call.BeginWrite();
    const bool ok = writer->Write(r);
    state->call.EndWrite();
    return ok;
  };
  bool open = true;
  for (Job& job : state->jobs) {
    Response r = Tagged<Response>(job.label);
    *r.mutable_header() = job.header;
    open = open && write(r);
  }
  if (!open) state->queue.Close();
  Response message;
  bool withdrawn = false;
  while (true) {
    if (context->IsCancelled()) state->client_gone = true;
    if (!withdrawn && (state->queue.closed() || state->client_gone)) {
      // The runs that have not started will not: take them back so the call ends now, not a
      // poll later (a reset call must give its handler thread back at once).
      state->queue.Close();
      state->queue.ProducerDone(pool_->Withdraw(ids));
      withdrawn = true;
    }
    const auto got = state->queue.Pop(&message, kWriterPoll);
    if (got == StreamQueue<Response>::PopResult::kFinished) break;
    if (got == StreamQueue<Response>::PopResult::kMessage) {
      if (!write(message)) state->queue.Close();
    }
  }
  std::move(finish).Invoke();
  if (absl::Status failure = state->Failure(); !failure.ok()) return ToGrpc(failure);
  return EndStatus(state->call, context);
}

// The writers the handlers stream through: the generated typed API and the split streamer the
// service routes its calls through (config/request_parsing.h).
template grpc::Status Service::AdmitAndStream<v1::SimulateResponse>(
    grpc::ServerContext*, grpc::ServerWriter<v1::SimulateResponse>*, std::vector<PlannedRun>,
    bool);
template grpc::Status Service::AdmitAndStream<v1::CompareResponse>(
    grpc::ServerContext*, grpc::ServerWriter<v1::CompareResponse>*, std::vector<PlannedRun>,
    bool);
template grpc::Status Service::AdmitAndStream<v1::SimulateResponse>(
    grpc::ServerContext*, grpc::ServerSplitStreamer<grpc::ByteBuffer, v1::SimulateResponse>*,
    std::vector<PlannedRun>, bool);
template grpc::Status Service::AdmitAndStream<v1::CompareResponse>(
    grpc::ServerContext*, grpc::ServerSplitStreamer<grpc::ByteBuffer, v1::CompareResponse>*,
    std::vector<PlannedRun>, bool);

}  // namespace armbench::server
