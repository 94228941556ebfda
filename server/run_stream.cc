#include "server/run_stream.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "grpcpp/impl/codegen/proto_utils.h"
#include "server/chunk_sink.h"
#include "server/service_call.h"
#include "server/stream_queue.h"
#include "sim/simulation.h"
#include "spdlog/spdlog.h"

namespace armbench::server {
namespace {

// Sample bytes that may wait per run between its worker and the stream's writer: enough chunks
// to ride out the writer being descheduled for a few milliseconds without stalling the
// simulation, few enough that a slow reader costs a bounded 2 MiB per run.
constexpr std::int64_t kQueuedBytesPerRun = 2 << 20;
constexpr std::int64_t kMinQueuedPerRun = 2, kMaxQueuedPerRun = 16;
// A write that has waited this long on the client pauses the call's runs (parked) until a write
// completes: a client that takes no data gets no CPU, not a full queue's worth of it.
constexpr std::int64_t kParkAfterNs = 100'000'000;  // 100 ms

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

std::string Joined(const std::vector<std::string>& run_ids) {
  std::string joined;
  for (const std::string& id : run_ids) absl::StrAppend(&joined, joined.empty() ? "" : ",", id);
  return joined;
}

class Finished final : public grpc::ServerWriteReactor<grpc::ByteBuffer> {
 public:
  Finished(CallRegistry& calls, grpc::Status status) : calls_(calls) { Finish(std::move(status)); }
  void OnDone() override {
    calls_.NoteCallEnded();
    delete this;
  }

 private:
  CallRegistry& calls_;
};

// What a call's runs share with its reactor: owned jointly (shared_ptr) by the reactor and
// every task, so a task never refers into a reactor that is gone.
struct StreamState {
  StreamState(std::vector<PlannedRun> runs, std::vector<std::string> ids,
              grpc::ServerContextBase* context, std::function<void()> wake_writer)
      // Room for every run's header to start with; each run adds its chunks' once built.
      : queue(runs.size(), static_cast<int>(runs.size()), std::move(wake_writer)),
        planned(std::move(runs)),
        run_ids(std::move(ids)),
        jobs(planned.size()),
        call(context, [this] { queue.Close(); }, Joined(run_ids),
             [this] { queue.NotifyProgress(); }) {}

  StreamQueue<grpc::ByteBuffer> queue;
  std::vector<PlannedRun> planned;  // run i's, moved into jobs[i] by its task
  const std::vector<std::string> run_ids;
  std::vector<Job> jobs;            // jobs[i]: built by run i's task, on its worker
  Call call;
  std::atomic<bool> client_gone{false};  // OnCancel came

  // The connection's share of the call's runs (ConnectionQuota) bounds what one client has
  // queued or computing: it goes back once every run has left its worker (or was withdrawn),
  // not when the last message reaches the client. Under a flood a finished run's summary may
  // wait seconds in gRPC's callback threads; counting it would refuse that client's next calls
  // for runs that no longer take a slot.
  void HoldShare(ConnectionQuota::Hold hold) {
    std::lock_guard lock(share_mu);
    share.emplace(std::move(hold));
    runs_not_done = static_cast<int>(planned.size());
  }
  // `n` runs left their workers (or never will run): the last gives the share back.
  void RunsDone(int n) {
    std::lock_guard lock(share_mu);
    runs_not_done -= n;
    if (runs_not_done <= 0) share.reset();
  }
  // The call's end: nothing is held any more, whatever the runs' state.
  void ReleaseShare() {
    std::lock_guard lock(share_mu);
    share.reset();
  }

  // The first failure inside a run (an exception), for the call's INTERNAL status.
  void Fail(absl::Status what) {
    failure.Set(std::move(what));
    queue.Close();  // the call ends now; the other runs stop within one chunk
  }
  absl::Status Failure() const { return failure.Get(); }

 private:
  FirstFailure failure;
  std::mutex share_mu;  // guards share and runs_not_done
  std::optional<ConnectionQuota::Hold> share;
  int runs_not_done{0};
};

// One run of the call, on its pool worker: samples in chunks into the queue, then its summary.
template <class Response>
void RunJob(const CallDeps& deps, std::size_t index, StreamState& state, bool summary_only) {
  // A call its client reset (a stream flood opens and resets calls by the thousand) builds
  // nothing: a simulation costs milliseconds of CPU (seconds for the pre-run check of a very
  // long run, which polls the same). The build is computing, so it runs here, on the worker.
  // A shutdown does not stop the build: a run that waited in the queue still sends its header
  // and its cancelled summary (below), as every admitted run does.
  grpc::ServerContextBase* const context = state.call.context;
  if (context->IsCancelled() || state.queue.closed()) return;
  absl::StatusOr<Job> built =
      deps.runs.BuildJob(std::move(state.planned[index]), state.run_ids[index],
                         [context] { return context->IsCancelled(); });
  if (!built.ok()) {
    // The request's error ends the call with it (the first run's to fail).
    if (!absl::IsCancelled(built.status())) state.Fail(built.status());
    return;
  }
  Job& job = state.jobs[index] = *std::move(built);
  // The messages of this run that may wait for the writer: as many chunks of its size as fit
  // in kQueuedBytesPerRun, within [kMinQueuedPerRun, kMaxQueuedPerRun].
  const std::int64_t chunk_bytes = ChunkSink::ChunkBytes(job.sim->signals(), job.chunk_samples);
  state.queue.AddCapacity(static_cast<std::size_t>(
      std::clamp(kQueuedBytesPerRun / chunk_bytes, kMinQueuedPerRun, kMaxQueuedPerRun)));
  const auto push = [&](const Response& r) {
    bool parked = false;
    const bool pushed =
        state.queue.Push(Serialized(r), [&] { parked = deps.pool.Park(); });
    if (parked) deps.pool.Unpark();  // resumes into a free worker only
    return pushed;
  };
  {
    Response header = Tagged<Response>(job.label);
    *header.mutable_header() = job.header;
    if (!push(header)) return;  // the call ended meanwhile
  }
  if (deps.run_hook) deps.run_hook(job.run_id);
  const scenarios::Scenario& s = job.sim->scenario();
  spdlog::info("run {} start: preset={} controller={}{} steps={} dt={} samples={}", job.run_id,
               SceneName(s), s.controller.name,
               job.label.empty() ? "" : absl::StrCat(" label=", job.label), job.sim->total_steps(),
               s.options.dt, summary_only ? 0 : job.sim->expected_samples());
  // The client's reset is seen here directly, not only once the writer notices it.
  const std::function<bool()> cancelled = [&] {
    return deps.serving.cancel_all() || state.queue.closed() || state.client_gone.load() ||
           state.call.context->IsCancelled();
  };
  // A push that finds the stream full parks the run (push above): its worker and admission
  // slot serve others meanwhile (a client that stops reading must not hold a CPU slot for
  // --stall-timeout).
  // A run whose writer has waited on the client for kParkAfter is paused (parked) before it
  // computes more; the writer's next completed write (or the call's end, or shutdown) resumes it.
  const auto pause_while_client_waits = [&] {
    if (state.call.WaitingNs(NowNs()) < kParkAfterNs) return;
    const bool parked = deps.pool.Park();
    state.queue.WaitForProgress([&] {
      return state.call.WaitingNs(NowNs()) < kParkAfterNs || deps.serving.cancel_all();
    });
    if (parked) deps.pool.Unpark();
  };
  sim::RunResult result;
  std::vector<v1::SampleChunk> stored_chunks;  // with --store-samples: what the client got
  const bool store_samples = deps.runs.StoresSamples();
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
          if (!push(r)) return false;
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
    result.detail = deps.serving.CancelDetail(state.call);
  }
  Response r = Tagged<Response>(job.label);
  *r.mutable_summary() = config::SummaryToProto(result);
  deps.runs.StoreEnded(job.header, job.label, job.context, r.summary(), std::move(stored_chunks));
  push(r);
  spdlog::info("run {} end: preset={} controller={} reason={} steps={} samples={} wall={:.3f}s{}",
               job.run_id, SceneName(s), s.controller.name,
               sim::EndReasonName(result.reason), result.steps, result.samples,
               result.wall_time_s,
               result.detail.empty() ? "" : absl::StrCat(" (", result.detail, ")"));
}

// The call's reactor. It holds the write token while a write is in flight or it decides the next
// step; an idle writer is woken by the queue (a run pushed, the last run ended) and takes the
// token back. Whoever holds the token is the only one that starts a write or finishes, and does
// nothing with the reactor after that (OnDone may delete it at once).
template <class Response>
class RunStream final : public grpc::ServerWriteReactor<grpc::ByteBuffer> {
 public:
  RunStream(const CallDeps& deps, grpc::CallbackServerContext* context)
      : deps_(deps), context_(context) {}

  void Start(std::vector<PlannedRun> planned, bool summary_only) {
    // Admission first: a simulation (a Bullet world, compiled expressions) is built only for a
    // run that has its slot, so a busy server refuses in microseconds and a flood of calls
    // costs no more memory than the runs the server can hold.
    const std::string connection = context_->peer();
    const int runs = static_cast<int>(planned.size());
    auto held = deps_.connections.TryTake(connection, runs);
    if (!held) return Finish(BusyConnection(deps_.connections, connection, deps_.pool, runs));
    auto admission = deps_.pool.TryAdmit(runs);
    if (!admission) {
      held.reset();
      return Finish(Busy(deps_.pool, absl::StrCat("this call needs ", planned.size())));
    }
    std::vector<std::string> run_ids;
    for (std::size_t i = 0; i < planned.size(); ++i) run_ids.push_back(deps_.runs.NewRunId());
    state_ = std::make_shared<StreamState>(std::move(planned), std::move(run_ids), context_,
                                           [this] { Drive(); });
    state_->HoldShare(*std::move(held));
    registration_.emplace(deps_.calls, state_->call);
    std::vector<WorkerPool::Task> tasks;
    for (std::size_t i = 0; i < state_->jobs.size(); ++i) {
      tasks.push_back([deps = &deps_, state = state_, i, summary_only] {
        absl::Status failure = Contained(state->run_ids[i],
                                         [&] { RunJob<Response>(*deps, i, *state, summary_only); });
        if (!failure.ok()) state->Fail(std::move(failure));
      });
    }
    // A run's producer slot goes back once its worker is counted free: the call finishes only
    // then, so a call that has ended never still counts against admission.
    // (Its share first: a client that sees its call end finds nothing held.)
    admission->Submit(std::move(tasks), &ids_, [state = state_] {
      state->RunsDone(1);
      state->queue.ProducerDone();
    });
    Drive();
  }

  void OnWriteDone(bool ok) override {
    state_->call.EndWrite();
    state_->queue.NotifyProgress();  // a run paused on the client may go on
    if (!ok) EndRuns();  // the stream broke: the runs stop within one chunk
    Drive();
  }

  void OnCancel() override {
    if (!state_) return;  // refused: Finish is under way
    state_->client_gone = true;
    EndRuns();
  }

  void OnDone() override {
    deps_.calls.NoteCallEnded();
    delete this;
  }

 private:
  // The runs that have not started never will; the queue closes, so the running ones stop.
  void EndRuns() {
    state_->queue.Close();
    const int withdrawn = deps_.pool.Withdraw(ids_);
    state_->RunsDone(withdrawn);
    state_->queue.ProducerDone(withdrawn);
  }

  // The write token's next step: a header, a queued message, nothing yet, or the status.
  void Drive() {
    switch (state_->queue.Take(&current_)) {
      case StreamQueue<grpc::ByteBuffer>::Next::kMessage:
        state_->call.BeginWrite();
        return StartWrite(&current_);
      case StreamQueue<grpc::ByteBuffer>::Next::kIdle:
        return;
      case StreamQueue<grpc::ByteBuffer>::Next::kFinished:
        break;
    }
    grpc::Status status =
        deps_.serving.FinalStatus(state_->Failure(), state_->call, context_);
    // Before the status reaches the client: a call it saw end holds nothing any more.
    registration_.reset();
    state_->ReleaseShare();
    Finish(std::move(status));
  }

  const CallDeps& deps_;
  grpc::CallbackServerContext* const context_;
  std::shared_ptr<StreamState> state_;
  std::optional<CallRegistry::Registration> registration_;
  grpc::ByteBuffer current_;  // the write in flight
  std::vector<std::uint64_t> ids_;  // the runs' pool tasks; set once, before any reaction
};

}  // namespace

grpc::ByteBuffer Serialized(const google::protobuf::MessageLite& message) {
  grpc::ByteBuffer bytes;
  bool own = false;
  grpc::SerializationTraits<google::protobuf::MessageLite>::Serialize(message, &bytes, &own);
  return bytes;
}

grpc::ServerWriteReactor<grpc::ByteBuffer>* FinishedStream(CallRegistry& calls,
                                                          grpc::Status status) {
  return new Finished(calls, std::move(status));
}

template <class Response>
grpc::ServerWriteReactor<grpc::ByteBuffer>* StartRunStream(const CallDeps& deps,
                                                          grpc::CallbackServerContext* context,
                                                          std::vector<PlannedRun> planned,
                                                          bool summary_only) {
  auto* stream = new RunStream<Response>(deps, context);
  stream->Start(std::move(planned), summary_only);
  return stream;
}

template grpc::ServerWriteReactor<grpc::ByteBuffer>* StartRunStream<v1::SimulateResponse>(
    const CallDeps&, grpc::CallbackServerContext*, std::vector<PlannedRun>, bool);
template grpc::ServerWriteReactor<grpc::ByteBuffer>* StartRunStream<v1::CompareResponse>(
    const CallDeps&, grpc::CallbackServerContext*, std::vector<PlannedRun>, bool);

}  // namespace armbench::server
