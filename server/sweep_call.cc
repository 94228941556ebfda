// The Sweep RPC (server/sweep_call.h). Every run is bounded, resolved and validated before any
// starts, without holding a slot of the pool; the call then keeps at most --workers of its runs
// admitted at a time, so a long sweep neither needs a queue slot per run nor shuts other calls
// out for its whole length (nor for its validation). A run's simulation is built on its worker
// when its turn comes (memory: one simulation per admitted run, not one per point).

#include "server/sweep_call.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "base/field_path.h"
#include "config/request_parsing.h"
#include "config/urdf_models.h"
#include "server/run_stream.h"
#include "server/service_call.h"
#include "server/stream_queue.h"
#include "spdlog/spdlog.h"
#include "store/run_queries.h"

namespace armbench::server {
namespace {

// The status with `prefix` in front of its field path, unless it is already there.
absl::Status Prefixed(const absl::Status& status, const std::string& prefix) {
  if (absl::StartsWith(status.message(), prefix)) return status;
  return absl::Status(status.code(), absl::StrCat(prefix, status.message()));
}

// One run of the sweep: what is echoed back, and the run resolved and checked (built on its
// worker).
struct SweepRun {
  const v1::SweepRun* run{nullptr};
  std::string run_id;
  PlannedRun planned;
  std::unique_ptr<sim::Simulation> built;  // the first window's, kept from the validation
};

// One run of a sweep into `out`, on its worker; INTERNAL when its validated scenario fails to
// build (the server's failure, not the request's).
absl::Status RunSweepRun(const CallDeps& deps, SweepRun& state, const Call& call,
                         const std::function<bool()>& cancelled, v1::SweepResponse* out) {
  if (deps.run_hook) deps.run_hook(state.run_id);
  const v1::SweepRun& run = *state.run;
  sim::RunResult result;
  v1::RunHeader header;
  v1::RunContext context;
  if (cancelled()) {
    result.reason = sim::EndReason::kCancelled;  // cancelled while it waited in the queue
  } else {
    // Validated before any run started: a failure here is the server's.
    absl::StatusOr<Job> job =
        state.built
            ? deps.runs.JobOf(std::move(state.planned), std::move(state.built), state.run_id)
            : deps.runs.BuildJob(std::move(state.planned), state.run_id, cancelled);
    if (absl::IsCancelled(job.status())) {
      result.reason = sim::EndReason::kCancelled;  // cancelled while its pre-run check ran
    } else if (!job.ok()) {
      return absl::InternalError(
          absl::StrCat("a validated run failed to build: ", job.status().message()));
    } else {
      spdlog::debug("sweep run {} start: point {} variant {} steps={}", job->run_id, run.point(),
                    run.variant(), job->sim->total_steps());
      result = job->sim->Run(nullptr, cancelled, kPollSteps);
      header = std::move(job->header);
      context = std::move(job->context);
    }
  }  // the simulation's memory goes as soon as the run is over, not with the call
  if (result.reason == sim::EndReason::kCancelled && result.detail.empty()) {
    result.detail = deps.serving.CancelDetail(call);
  }
  out->set_point(run.point());
  out->set_variant(run.variant());
  *out->mutable_coordinates() = run.coordinates();
  out->set_key(run.key());
  *out->mutable_header() = std::move(header);
  *out->mutable_summary() = config::SummaryToProto(result);
  deps.runs.StoreEnded(out->header(), run.variant(), context, out->summary(), {});
  spdlog::debug("sweep run {} end: reason={} steps={} wall={:.3f}s", state.run_id,
                sim::EndReasonName(result.reason), result.steps, result.wall_time_s);
  return absl::OkStatus();
}

// What a sweep's runs share with its reactor, owned jointly (shared_ptr) by the reactor, every
// task and a pending room notification, so none refers into a reactor that is gone.
struct SweepState : std::enable_shared_from_this<SweepState> {
  SweepState(const CallDeps& d, std::shared_ptr<const v1::SweepRequest> the_request,
             std::vector<SweepRun> all, int window_runs, grpc::ServerContextBase* context,
             std::string run_ids, std::function<void()> wake_writer)
      : deps(d),
        request(std::move(the_request)),
        window(window_runs),
        n(static_cast<int>(all.size())),
        // Summaries are small: the queue holds every run's, so no run ever waits for the writer.
        queue(all.size(), static_cast<int>(all.size()), std::move(wake_writer)),
        call(context, [this] { queue.Close(); }, std::move(run_ids)),
        runs(std::move(all)) {}

  const CallDeps& deps;
  const std::shared_ptr<const v1::SweepRequest> request;  // what runs[i].run points into
  const int window;
  const int n;
  StreamQueue<grpc::ByteBuffer> queue;
  Call call;
  std::vector<SweepRun> runs;
  std::atomic<int> finished{0};

  bool Cancelled() const {
    return deps.serving.cancel_all() || queue.closed() || call.context->IsCancelled();
  }

  // Keeps `window` runs admitted: submits the next ones while the window has room, the pool
  // admits them and no write waits on the client (a client that stops reading costs at most
  // the window's runs). When the pool is full it asks to be called again once a slot frees.
  // Called on start, as each run ends, as each write completes, and on room.
  void Pump() {
    // Read before the lock: the client went, the stream broke, or the server shuts down (then
    // the running runs end at their next poll and are delivered).
    const bool stop = call.context->IsCancelled() || queue.closed() || deps.serving.cancel_all();
    bool wait_for_room = false;
    std::optional<Unsubmitted> dropped;
    {
      std::lock_guard lock(mu);
      if (given_up) return;
      if (stop) {
        dropped = GiveUpLocked();
      } else {
        // TrySubmit under mu: the pool runs no callback of ours while it holds its own lock.
        while (next < n && next - finished.load() < window && !call.writing) {
          std::vector<WorkerPool::Task> one;
          one.push_back(Task(static_cast<std::size_t>(next)));
          if (!deps.pool.TrySubmit(std::move(one), &ids, [self = shared_from_this()] {
                self->Pump();
                self->queue.ProducerDone();
              })) {
            wait_for_room = !waiting_for_room;
            waiting_for_room = true;
            break;
          }
          ++next;
        }
      }
    }
    if (wait_for_room) {
      deps.pool.NotifyWhenRoom([self = shared_from_this()] {
        {
          std::lock_guard lock(self->mu);
          self->waiting_for_room = false;
        }
        self->Pump();
      });
    }
    if (dropped) Drop(*dropped);
  }

  // The stream broke or the client went: nothing more runs, the queue drops what waits.
  void End() {
    queue.Close();
    std::optional<Unsubmitted> dropped;
    {
      std::lock_guard lock(mu);
      if (!given_up) dropped = GiveUpLocked();
    }
    if (dropped) Drop(*dropped);
  }

  void Fail(absl::Status what) {
    failure.Set(std::move(what));
    queue.Close();  // the call ends now; the other runs stop at their next poll
  }
  absl::Status Failure() const { return failure.Get(); }

 private:
  // What a give-up takes back: the tasks submitted (those not started are withdrawn) and the
  // runs never submitted.
  struct Unsubmitted {
    std::vector<std::uint64_t> submitted;
    int never_submitted{0};
  };
  // No run is submitted from now on.
  Unsubmitted GiveUpLocked() {
    given_up = true;
    return {ids, n - next};
  }
  // Off mu: Withdraw runs the pool's room callbacks (this sweep's own among them).
  void Drop(const Unsubmitted& dropped) {
    queue.ProducerDone(deps.pool.Withdraw(dropped.submitted) + dropped.never_submitted);
  }

  WorkerPool::Task Task(std::size_t i) {
    return [self = shared_from_this(), i] {
      SweepRun& run = self->runs[i];
      absl::Status failed = Contained(run.run_id, [&]() -> absl::Status {
        v1::SweepResponse response;
        const std::function<bool()> cancelled = [&] { return self->Cancelled(); };
        if (absl::Status s = RunSweepRun(self->deps, run, self->call, cancelled, &response);
            !s.ok()) {
          return s;
        }
        ++self->finished;
        self->queue.Push(Serialized(response));
        return absl::OkStatus();
      });
      if (!failed.ok()) self->Fail(std::move(failed));
    };
  }

  std::mutex mu;  // guards next, ids, given_up, waiting_for_room
  int next{0};    // the next run to submit
  std::vector<std::uint64_t> ids;
  bool given_up{false};          // the runs not submitted were counted done
  bool waiting_for_room{false};  // a NotifyWhenRoom is pending
  FirstFailure failure;
};

class SweepCall final : public grpc::ServerWriteReactor<grpc::ByteBuffer> {
 public:
  SweepCall(const CallDeps& deps, grpc::CallbackServerContext* context)
      : deps_(deps), context_(context) {}

  // Validation, then the window's admission; on any refusal the call finishes at once.
  void Start(const grpc::ByteBuffer& bytes) {
    if (grpc::Status refused = Validate(bytes); !refused.ok()) return Finish(refused);
    Drive();
    state_->Pump();
  }

  void OnWriteDone(bool ok) override {
    state_->call.EndWrite();
    if (!ok) state_->End();
    state_->Pump();  // the writer caught up: the next runs may go
    Drive();
  }

  void OnCancel() override {
    if (state_) state_->End();
  }

  void OnDone() override {
    deps_.calls.NoteCallEnded();
    delete this;
  }

 private:
  grpc::Status Validate(const grpc::ByteBuffer& bytes);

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
    spdlog::info("sweep {} end: {} of {} runs finished", state_->call.runs,
                 state_->finished.load(), state_->n);
    grpc::Status status =
        deps_.serving.FinalStatus(state_->Failure(), state_->call, context_);
    registration_.reset();
    hold_.reset();
    Finish(std::move(status));
  }

  const CallDeps& deps_;
  grpc::CallbackServerContext* const context_;
  std::optional<ConnectionQuota::Hold> hold_;
  std::shared_ptr<SweepState> state_;
  std::optional<CallRegistry::Registration> registration_;
  grpc::ByteBuffer current_;  // the write in flight
};

grpc::Status SweepCall::Validate(const grpc::ByteBuffer& bytes) {
  if (deps_.serving.draining()) return Unavailable();
  if (context_->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
  auto parsed = std::make_shared<v1::SweepRequest>();
  if (absl::Status s = config::ParseRequest(bytes, parsed.get()); !s.ok()) return ToGrpc(s);
  const v1::SweepRequest& request = *parsed;
  const ServerOptions& options = deps_.options;
  const int n = request.runs_size();
  if (n == 0) return ToGrpc(absl::InvalidArgumentError("runs: must have >= 1 run, got 0"));
  if (n > options.max_sweep_runs) {
    return ToGrpc(absl::ResourceExhaustedError(
        absl::StrCat("runs: must have <= ", options.max_sweep_runs,
                     " runs (server limit --max-sweep-runs), got ", n)));
  }
  // Every run bounded, resolved and checked against the cost limits before anything is built:
  // each run is a run of its own, so each is bounded as a Simulate request would be, and the
  // call as a whole by its physics steps (what its pre-run checks and its runs cost grows with).
  std::vector<SweepRun> runs(static_cast<std::size_t>(n));
  std::int64_t total_steps = 0;
  config::UrdfParses urdf_parses;  // points with the same URDF parse it once, on the first build
  for (int i = 0; i < n; ++i) {
    const v1::SweepRun& run = request.runs(i);
    const std::string run_prefix = absl::StrCat("runs[", i, "].");
    const base::FieldPath request_path =
        base::FieldPath().Field("runs").Index(static_cast<std::size_t>(i)).Field("request");
    const base::FieldPath controller = request_path.Field("controller");
    const std::string prefix = absl::StrCat(request_path.str(), ".");
    if (absl::Status s = CheckRequestSize(run, deps_.limits, run_prefix); !s.ok()) {
      return ToGrpc(s);
    }
    // A study point's overrides travel in its request's `set`, applied as Simulate applies them.
    v1::SimulateRequest scratch;
    auto with_sets = WithSetsApplied(run.request(), deps_.limits, &scratch, prefix);
    if (!with_sets.ok()) return ToGrpc(Prefixed(with_sets.status(), prefix));
    const v1::SimulateRequest& r = **with_sets;
    auto resolved =
        config::ResolveScenario(r.preset(), r.scene(), r.faults(), r.reference(), r.options(),
                                r.params(), r.bindings());
    if (!resolved.ok()) return ToGrpc(Prefixed(resolved.status(), prefix));
    if (absl::Status s = config::ApplyController(r.controller(), controller, &resolved->scenario);
        !s.ok()) {
      return ToGrpc(Prefixed(s, prefix));
    }
    if (absl::Status s = CheckRunCost(resolved->scenario, options); !s.ok()) {
      return ToGrpc(Prefixed(s, prefix));
    }
    if (absl::Status s = store::CheckRunContext(r.context(), request_path.Field("context"));
        !s.ok()) {
      return ToGrpc(s);
    }
    // The run's steps as the simulation counts them; within --max-steps (CheckRunCost), so the
    // sum is compared without overflow.
    const scenarios::RunOptions& o = resolved->scenario.options;
    const std::int64_t steps = std::llround(o.duration / o.dt);
    if (steps > options.max_sweep_steps - total_steps) {
      return ToGrpc(absl::ResourceExhaustedError(absl::StrCat(
          "runs: the physics steps of a Sweep's runs (duration / dt each) must total <= ",
          options.max_sweep_steps, " (server limit --max-sweep-steps), got ",
          total_steps + steps, " by runs[", i, "] (", n, " runs)")));
    }
    total_steps += steps;
    urdf_parses.Share(&resolved->scenario.scene.arm);
    SweepRun& state = runs[static_cast<std::size_t>(i)];
    state.run = &run;
    state.planned = PlannedRun{*std::move(resolved), run.variant(), controller, nullptr};
    state.planned.context = r.context();
  }

  // A busy server refuses at once, before the validation (which may take long) is spent.
  const int window = std::min(n, deps_.pool.workers());
  if (!deps_.pool.HasRoom(1)) return Busy(deps_.pool, "this sweep needs 1 to start");
  // Every run validated before any starts, so a bad point refuses the whole call and names its
  // index: built one at a time, the first window's kept for their runs, the others dropped at
  // once (memory: the window's simulations and one more; they are built again on their turn).
  // No slot is held meanwhile (validation is bounded by --max-sweep-steps, not by the pool):
  // the runs are admitted afterwards, as workers free up.
  for (int i = 0; i < n; ++i) {
    if (context_->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
    if (deps_.serving.cancel_all()) return Unavailable();
    if (deps_.validation_hook) deps_.validation_hook(absl::StrCat("runs[", i, "]"));
    SweepRun& state = runs[static_cast<std::size_t>(i)];
    const std::string prefix = absl::StrCat("runs[", i, "].request.");
    auto sim = sim::Simulation::Create(state.planned.run.scenario, state.planned.controller_path,
                                       deps_.serving.Stopping(context_));
    if (absl::IsCancelled(sim.status())) return deps_.serving.BuildFailure(sim.status());
    if (!sim.ok()) return ToGrpc(Prefixed(sim.status(), prefix));
    if (i < window) state.built = *std::move(sim);
    state.run_id = deps_.runs.NewRunId();
  }

  // The connection's share (its window) once validated, as the pool's slots are.
  const std::string connection = context_->peer();
  auto held = deps_.connections.TryTake(connection, window);
  if (!held) return BusyConnection(deps_.connections, connection, deps_.pool, window);
  hold_.emplace(*std::move(held));
  std::string run_ids =
      absl::StrCat(runs.front().run_id, n > 1 ? absl::StrCat("..", runs.back().run_id) : "");
  state_ = std::make_shared<SweepState>(deps_, std::move(parsed), std::move(runs), window, context_,
                                        std::move(run_ids), [this] { Drive(); });
  registration_.emplace(deps_.calls, state_->call);
  spdlog::info("sweep {}: {} runs, {} at a time", state_->call.runs, n, window);
  return grpc::Status::OK;
}

}  // namespace

grpc::ServerWriteReactor<grpc::ByteBuffer>* StartSweepCall(const CallDeps& deps,
                                                          grpc::CallbackServerContext* context,
                                                          const grpc::ByteBuffer& request) {
  auto* call = new SweepCall(deps, context);
  call->Start(request);
  return call;
}

}  // namespace armbench::server
