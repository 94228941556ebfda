// The Sweep RPC: many summary-only runs (a study's points) on the worker pool, each streamed as
// it finishes. Every run is bounded (the call's physics steps too: --max-sweep-steps), resolved
// and validated before any starts, without holding a slot of the pool; the call then keeps at
// most --workers of its runs admitted at a time, so a long sweep neither needs a queue slot per
// run nor shuts other calls out for its whole length (nor for its validation). A run's
// simulation is built on its worker when its turn comes (memory: one simulation per admitted
// run, not one per point).

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/cleanup/cleanup.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "base/field_path.h"
#include "config/urdf_models.h"
#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/sync_stream.h"
#include "server/service.h"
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

}  // namespace

// One run of the sweep: what is echoed back, and the run resolved and checked (built on its
// worker).
struct Service::SweepRunState {
  const v1::SweepRun* run{nullptr};
  std::string run_id;
  PlannedRun planned;
  std::unique_ptr<sim::Simulation> built;  // the first window's, kept from the validation
};

namespace {

// What a sweep's runs share with its handler, owned jointly (shared_ptr) by the handler and
// every task, so no task refers into the handler's stack frame whichever way it leaves.
struct SweepState {
  SweepState(std::size_t n, grpc::ServerContext* context, std::string run_ids)
      : queue(n, static_cast<int>(n)), call(context, [this] { queue.Close(); }, std::move(run_ids)) {}

  // Summaries are small: the queue holds every run's, so no run ever waits for the writer.
  StreamQueue<v1::SweepResponse> queue;
  Call call;
  std::vector<Service::SweepRunState> runs;
  std::atomic<int> finished{0};

  void Fail(absl::Status what) {
    failure.Set(std::move(what));
    queue.Close();  // the call ends now; the other runs stop at their next poll
  }
  absl::Status Failure() const { return failure.Get(); }

 private:
  FirstFailure failure;
};

}  // namespace

absl::Status Service::RunSweepRun(SweepRunState& state, const Call& call,
                                  const std::function<bool()>& cancelled,
                                  v1::SweepResponse* out) {
  if (run_hook_) run_hook_(state.run_id);
  const v1::SweepRun& run = *state.run;
  sim::RunResult result;
  v1::RunHeader header;
  v1::RunContext context;
  if (cancelled()) {
    result.reason = sim::EndReason::kCancelled;  // cancelled while it waited in the queue
  } else {
    // Validated on the handler before any run started: a failure here is the server's.
    absl::StatusOr<Job> job =
        state.built ? JobOf(std::move(state.planned), std::move(state.built), state.run_id)
                    : BuildJob(std::move(state.planned), state.run_id, cancelled);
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
    result.detail = CancelDetail(call);
  }
  out->set_point(run.point());
  out->set_variant(run.variant());
  *out->mutable_coordinates() = run.coordinates();
  out->set_key(run.key());
  *out->mutable_header() = std::move(header);
  *out->mutable_summary() = config::SummaryToProto(result);
  StoreEnded(out->header(), run.variant(), context, out->summary(), {});
  spdlog::debug("sweep run {} end: reason={} steps={} wall={:.3f}s", state.run_id,
                sim::EndReasonName(result.reason), result.steps, result.wall_time_s);
  return absl::OkStatus();
}

grpc::Status Service::Sweep(grpc::ServerContext* context, const v1::SweepRequest* request,
                            grpc::ServerWriter<v1::SweepResponse>* writer) {
  return SweepWith(context, *request, writer);
}

template <class Writer>
grpc::Status Service::SweepWith(grpc::ServerContext* context, const v1::SweepRequest& request,
                                Writer* writer) {
  const absl::Cleanup ended = [this] { calls_.NoteCallEnded(); };
  if (draining_) return Unavailable();
  if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
  const int n = request.runs_size();
  if (n == 0) return ToGrpc(absl::InvalidArgumentError("runs: must have >= 1 run, got 0"));
  if (n > options_.max_sweep_runs) {
    return ToGrpc(absl::ResourceExhaustedError(
        absl::StrCat("runs: must have <= ", options_.max_sweep_runs,
                     " runs (server limit --max-sweep-runs), got ", n)));
  }
  // Every run bounded, resolved and checked against the cost limits before anything is built:
  // each run is a run of its own, so each is bounded as a Simulate request would be, and the
  // call as a whole by its physics steps (what its pre-run checks and its runs cost grows with).
  std::vector<SweepRunState> runs(static_cast<std::size_t>(n));
  std::int64_t total_steps = 0;
  config::UrdfParses urdf_parses;  // points with the same URDF parse it once, on the first build
  for (int i = 0; i < n; ++i) {
    const v1::SweepRun& run = request.runs(i);
    const std::string run_prefix = absl::StrCat("runs[", i, "].");
    const base::FieldPath request_path =
        base::FieldPath().Field("runs").Index(static_cast<std::size_t>(i)).Field("request");
    const base::FieldPath controller = request_path.Field("controller");
    const std::string prefix = absl::StrCat(request_path.str(), ".");
    if (absl::Status s = CheckRequestSize(run, limits_, run_prefix); !s.ok()) return ToGrpc(s);
    // A study point's overrides travel in its request's `set`, applied as Simulate applies them.
    v1::SimulateRequest scratch;
    auto with_sets = WithSetsApplied(run.request(), limits_, &scratch, prefix);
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
    if (absl::Status s = CheckRunCost(resolved->scenario, options_); !s.ok()) {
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
    if (steps > options_.max_sweep_steps - total_steps) {
      return ToGrpc(absl::ResourceExhaustedError(absl::StrCat(
          "runs: the physics steps of a Sweep's runs (duration / dt each) must total <= ",
          options_.max_sweep_steps, " (server limit --max-sweep-steps), got ",
          total_steps + steps, " by runs[", i, "] (", n, " runs)")));
    }
    total_steps += steps;
    urdf_parses.Share(&resolved->scenario.scene.arm);
    SweepRunState& state = runs[static_cast<std::size_t>(i)];
    state.run = &run;
    state.planned = PlannedRun{*std::move(resolved), run.variant(), controller, nullptr};
    state.planned.context = r.context();
  }

  // A busy server refuses at once, before the validation (which may take long) is spent.
  const int window = std::min(n, pool_->workers());
  if (!pool_->HasRoom(1)) return Busy(*pool_, "this sweep needs 1 to start");
  // Every run validated before any starts, so a bad point refuses the whole call and names its
  // index: built one at a time, the first window's kept for their runs, the others dropped at
  // once (memory: the window's simulations and one more; they are built again on their turn).
  // No slot is held meanwhile (validation is bounded by --max-sweep-steps, not by the pool):
  // the runs are admitted afterwards, as workers free up.
  for (int i = 0; i < n; ++i) {
    if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
    if (cancel_all_) return Unavailable();
    if (validation_hook_) validation_hook_(absl::StrCat("runs[", i, "]"));
    SweepRunState& state = runs[static_cast<std::size_t>(i)];
    const std::string prefix = absl::StrCat("runs[", i, "].request.");
    auto sim = sim::Simulation::Create(state.planned.run.scenario, state.planned.controller_path,
                                       Stopping(context));
    if (absl::IsCancelled(sim.status())) return BuildFailure(sim.status());
    if (!sim.ok()) return ToGrpc(Prefixed(sim.status(), prefix));
    if (i < window) state.built = *std::move(sim);
    state.run_id = NewRunId();
  }

  // The connection's share (its window) once validated, as the pool's slots are.
  const std::string connection = context->peer();
  const auto held = connections_.TryTake(connection, window);
  if (!held) return BusyConnection(connections_, connection, *pool_, window);
  const auto state = std::make_shared<SweepState>(
      static_cast<std::size_t>(n), context,
      absl::StrCat(runs.front().run_id, n > 1 ? absl::StrCat("..", runs.back().run_id) : ""));
  state->runs = std::move(runs);
  const CallRegistry::Registration registration(calls_, state->call);
  const auto client_gone = [context] { return context->IsCancelled(); };
  const std::function<bool()> cancelled = [this, state_ptr = state.get(), client_gone] {
    return cancel_all_.load() || state_ptr->queue.closed() || client_gone();
  };
  const auto task = [this, &state, &cancelled, client_gone](std::size_t i) -> WorkerPool::Task {
    return [this, state, cancelled, client_gone, i] {
      // Whatever happens in the run, its producer slot is given back (the writer waits for it).
      const absl::Cleanup done = [&state] { state->queue.ProducerDone(); };
      SweepRunState& run = state->runs[i];
      absl::Status failure = Contained(run.run_id, [&]() -> absl::Status {
        v1::SweepResponse response;
        if (absl::Status s = RunSweepRun(run, state->call, cancelled, &response); !s.ok()) {
          return s;
        }
        ++state->finished;
        state->queue.Push(std::move(response), client_gone);
        return absl::OkStatus();
      });
      if (!failure.ok()) state->Fail(std::move(failure));
    };
  };
  std::vector<std::uint64_t> ids;
  spdlog::info("sweep {}: {} runs, {} at a time", state->call.runs, n, window);
  int next = 0;           // the next run to submit
  bool given_up = false;  // the runs not submitted were counted done
  // On every way out of this frame: the runs that have not started never will, and the frame
  // is left only once every run's worker is free.
  absl::Cleanup finish = [&] {
    state->queue.Close();
    state->queue.ProducerDone(pool_->Withdraw(ids) + (given_up ? 0 : n - next));
    given_up = true;
    pool_->WaitDone(ids);
  };
  // Stops submitting; the runs not started are taken back and counted done. `keep`: what is
  // queued or still finishing is delivered (shutdown: no finished point is lost).
  const auto give_up = [&](bool keep) {
    if (!keep) state->queue.Close();
    if (given_up) return;
    state->queue.ProducerDone(pool_->Withdraw(ids) + (n - next));
    given_up = true;
  };
  bool open = true;
  v1::SweepResponse message;
  while (true) {
    // Keep `window` runs admitted; when the pool is full (other calls), try again later. While
    // the writer waits on its client nothing new is submitted (the loop is in Write), so a
    // client that stops reading costs at most the window's runs.
    while (!given_up && next < n && next - state->finished.load() < window && !cancelled()) {
      std::vector<WorkerPool::Task> one;
      one.push_back(task(static_cast<std::size_t>(next)));
      if (!pool_->TrySubmit(std::move(one), &ids)) break;
      ++next;
    }
    // Before the wait, not after it: a reset call gives its handler thread back at once.
    if (client_gone() || state->queue.closed()) {
      give_up(false);
    } else if (cancel_all_) {
      give_up(true);  // shutdown: the running runs end at their next poll and are delivered
    }
    const auto got = state->queue.Pop(&message, std::chrono::milliseconds(50));
    if (got == StreamQueue<v1::SweepResponse>::PopResult::kFinished) break;
    if (got == StreamQueue<v1::SweepResponse>::PopResult::kMessage) {
      state->call.BeginWrite();
      open = writer->Write(message);
      state->call.EndWrite();
      if (!open) give_up(false);
    }
  }
  std::move(finish).Invoke();
  spdlog::info("sweep {} end: {} of {} runs finished", state->call.runs, state->finished.load(),
               n);
  if (absl::Status failure = state->Failure(); !failure.ok()) return ToGrpc(failure);
  return EndStatus(state->call, context);
}

// The writers Sweep streams through: the generated typed API and the split streamer the
// service routes its calls through (config/request_parsing.h).
template grpc::Status Service::SweepWith(grpc::ServerContext*, const v1::SweepRequest&,
                                         grpc::ServerWriter<v1::SweepResponse>*);
template grpc::Status Service::SweepWith(
    grpc::ServerContext*, const v1::SweepRequest&,
    grpc::ServerSplitStreamer<grpc::ByteBuffer, v1::SweepResponse>*);

}  // namespace armbench::server
