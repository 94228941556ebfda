// Service::Control: a simulation whose controller is the client's (RemoteController), run in
// lockstep on the call's handler thread while the call holds a worker slot.
//
// Why the handler thread: every tick is one Write (the observation) and one Read (u) on the
// stream; running the loop where the stream lives costs no thread hand-off per tick (a pool
// worker would need two: observation out, u in). Admission still goes through the worker pool:
// a placeholder task holds a worker for the length of the run, so Control, Simulate and Compare
// share one bound on concurrent runs and one queue.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <latch>
#include <memory>
#include <mutex>
#include <span>
#include <stop_token>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/cleanup/cleanup.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/check.h"
#include "base/field_path.h"
#include "config/overrides.h"
#include "grpcpp/alarm.h"
#include "scenes/plant_factory.h"
#include "server/chunk_sink.h"
#include "server/remote_controller.h"
#include "server/service.h"
#include "server/service_call.h"
#include "spdlog/spdlog.h"

namespace armbench::server {
namespace {

using Clock = std::chrono::steady_clock;

// The tick timeout when the request does not set one, and its bound [s].
constexpr double kDefaultTickTimeout = 10.0;
constexpr double kMaxTickTimeout = 600.0;

// Copies an Eigen vector into a repeated field sized once (no allocation per tick).
void Fill(google::protobuf::RepeatedField<double>* field, const Eigen::Ref<const Eigen::VectorXd>& v) {
  std::copy_n(v.data(), v.size(), field->mutable_data());
}

// What the handler waits on its client for.
enum class Waiting { kAnswer, kWrite };

// An answer awaited this long parks the call's worker slot (server/worker_pool.h): a client
// that thinks slowly holds no CPU slot while ordinary requests wait. Far above a tick's usual
// round trip (the lockstep waits every tick), so a working client keeps its slot.
constexpr std::int64_t kAnswerParkAfterNs = 1'000'000'000;  // 1 s
// A write held back this long by the client's receive window parks the slot too, as a Simulate's
// run parks on its full stream (server/streaming.cc): a client that does not read holds no
// worker for --stall-timeout. A write that is not held back completes at once.
constexpr std::int64_t kWriteParkAfterNs = 100'000'000;  // 100 ms
// How long the tick timeout's summary may wait on the client before the call is cancelled.
constexpr auto kSummaryWriteGrace = std::chrono::seconds(1);

// Watches, off the handler thread, the handler's waits on its client. An answer awaited longer
// than the timeout runs `on_timeout` once (on the watch thread, while the handler is still
// blocked in Read) and End() reports it. A wait that lasts (an answer kAnswerParkAfterNs, a
// write kWriteParkAfterNs) calls `park` (true: parked) once, and End() then `unpark`.
//
// Begin/End cost one uncontended lock each and wake nobody while waits follow each other: the
// watch thread looks at the wait in progress every kWriteParkAfterNs at most (sooner when the
// timeout falls due); with nothing to watch it sleeps until Begin wakes it.
class WaitWatch {
 public:
  WaitWatch(double timeout_s, std::function<void()> on_timeout,
            std::function<bool()> park = {}, std::function<void()> unpark = {})
      : timeout_ns_(static_cast<std::int64_t>(timeout_s * 1e9)),
        on_timeout_(std::move(on_timeout)),
        park_(std::move(park)),
        unpark_(std::move(unpark)),
        thread_([this](std::stop_token stop) { Watch(stop); }) {}
  ~WaitWatch() {
    thread_.request_stop();
    cv_.notify_all();
  }
  WaitWatch(const WaitWatch&) = delete;
  WaitWatch& operator=(const WaitWatch&) = delete;

  /// The handler now waits on its client for `what`.
  void Begin(Waiting what) {
    std::lock_guard lock(mu_);
    since_ns_ = NowNs();
    what_ = what;
    park_tried_ = false;
    ++begun_;
    if (idle_) cv_.notify_one();
  }
  /// The wait is over; false when the timeout fired first (on_timeout has then returned).
  bool End() {
    bool unpark = false, fired = false;
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [this] { return !timing_out_; });  // until on_timeout has returned
      since_ns_ = 0;
      unpark = parked_;
      parked_ = false;
      fired = fired_;
    }
    if (unpark) unpark_();  // off the lock: it waits for a free worker
    return !fired;
  }

 private:
  void Watch(std::stop_token stop) {
    std::unique_lock lock(mu_);
    while (!stop.stop_requested()) {
      // Nothing to watch: no wait in progress, or a write whose parking is settled (writes
      // have no timeout of their own: the stall watchdog has theirs). Until the next Begin.
      if (since_ns_ == 0 || (what_ == Waiting::kWrite && (park_tried_ || !park_))) {
        idle_ = true;
        const std::uint64_t seen = begun_;
        cv_.wait(lock, stop, [&] { return begun_ != seen; });
        idle_ = false;
        continue;
      }
      const std::int64_t now = NowNs();
      const std::int64_t waited = now - since_ns_;
      std::int64_t sleep_ns = kWriteParkAfterNs;
      if (what_ == Waiting::kAnswer) {
        if (waited >= timeout_ns_) {
          fired_ = true;
          timing_out_ = true;
          lock.unlock();
          on_timeout_();  // off the lock; End() returns only once it has (the summary is out)
          lock.lock();
          timing_out_ = false;
          cv_.notify_all();
          break;
        }
        sleep_ns = std::min(sleep_ns, timeout_ns_ - waited);
      }
      const std::int64_t park_after =
          what_ == Waiting::kAnswer ? kAnswerParkAfterNs : kWriteParkAfterNs;
      if (park_ && !park_tried_ && waited >= park_after) {
        park_tried_ = true;
        parked_ = park_();  // under the lock, which End() takes: never blocks (WorkerPool::Park)
      }
      cv_.wait_for(lock, stop, std::chrono::nanoseconds(sleep_ns), [] { return false; });
    }
    if (parked_) {  // stopped while parked (the handler left its wait by another way)
      parked_ = false;
      lock.unlock();
      unpark_();
    }
  }

  const std::int64_t timeout_ns_;
  std::function<void()> on_timeout_;
  std::function<bool()> park_;
  std::function<void()> unpark_;
  std::mutex mu_;  // guards the wait in progress and the flags below
  std::condition_variable_any cv_;  // a wait begun, on_timeout_ returned, or stop
  std::int64_t since_ns_{0};  // guarded by mu_; 0 while the handler does not wait
  Waiting what_{Waiting::kAnswer};  // guarded by mu_
  std::uint64_t begun_{0};    // guarded by mu_: waits begun so far
  bool park_tried_{false};    // guarded by mu_: park_ was called for the wait in progress
  bool idle_{false};          // guarded by mu_: the watch thread sleeps until Begin
  bool fired_{false};         // guarded by mu_
  bool timing_out_{false};    // guarded by mu_: on_timeout_ is running (off the lock)
  bool parked_{false};        // guarded by mu_
  std::jthread thread_;       // last: stopped and joined first
};

// A worker slot held by a placeholder task: Acquired() once a worker runs it, Release() lets
// it return.
struct WorkerSlot {
  std::mutex mu;  // guards started and released
  std::condition_variable cv;
  bool started{false};
  bool released{false};

  void Hold() {
    std::unique_lock lock(mu);
    started = true;
    cv.notify_all();
    cv.wait(lock, [this] { return released; });
  }
  void Release() {
    {
      std::lock_guard lock(mu);
      released = true;
    }
    cv.notify_all();
  }
};

}  // namespace

namespace {

// The generated typed stream (what gRPC calls Control with when the service does not route it).
class TypedControlStream final : public Service::ControlStream {
 public:
  explicit TypedControlStream(
      grpc::ServerReaderWriter<v1::ControlResponse, v1::ControlRequest>* stream)
      : stream_(stream) {}
  bool Read(v1::ControlRequest* message) override { return stream_->Read(message); }
  bool Write(const v1::ControlResponse& message) override { return stream_->Write(message); }

 private:
  grpc::ServerReaderWriter<v1::ControlResponse, v1::ControlRequest>* stream_;
};

}  // namespace

grpc::Status Service::Control(
    grpc::ServerContext* context,
    grpc::ServerReaderWriter<v1::ControlResponse, v1::ControlRequest>* stream) {
  TypedControlStream typed(stream);
  return ControlWith(context, typed);
}

grpc::Status Service::ControlWith(grpc::ServerContext* context, ControlStream& stream_ref) {
  ControlStream* const stream = &stream_ref;
  const absl::Cleanup ended = [this] { calls_.NoteCallEnded(); };
  if (draining_) return Unavailable();
  v1::ControlRequest first;
  {
    // A client that opens the call and sends nothing must not hold this thread either. Only
    // a cancel ends the blocked Read, and the cancel carries the reason (TryCancel's would be
    // gRPC's "Cancelled on the server side").
    const grpc::Status no_start =
        Error(grpc::StatusCode::CANCELLED,
              absl::StrCat("the client sent no ControlStart within ",
                           base::Shortest(kDefaultTickTimeout), " s"));
    WaitWatch start_watch(kDefaultTickTimeout,
                          [context, &no_start] { CancelWithStatus(context, no_start); });
    start_watch.Begin(Waiting::kAnswer);
    const bool got = stream->Read(&first);
    if (!start_watch.End()) return no_start;
    if (!got && !stream->parse_error().ok()) return ToGrpc(stream->parse_error());
    if (!got) {
      return Error(grpc::StatusCode::CANCELLED,
                   "the client ended the call before its ControlStart");
    }
  }
  if (!first.has_start()) {
    return Error(grpc::StatusCode::INVALID_ARGUMENT,
                 "start: the first message must be a ControlStart, got a ControlAction");
  }
  // Sizes before anything is parsed or resolved, costs before admission, admission before
  // building.
  v1::ControlStart scratch;
  auto with_sets = WithSetsApplied(first.start(), limits_, &scratch);
  if (!with_sets.ok()) return ToGrpc(with_sets.status());
  const v1::ControlStart& start = **with_sets;
  const double tick_timeout = start.has_tick_timeout() ? start.tick_timeout() : kDefaultTickTimeout;
  if (!(std::isfinite(tick_timeout) && tick_timeout > 0 && tick_timeout <= kMaxTickTimeout)) {
    return Error(grpc::StatusCode::INVALID_ARGUMENT,
                 absl::StrCat("tick_timeout: must be > 0 and <= ", base::Shortest(kMaxTickTimeout),
                              " s, got ", base::Shortest(tick_timeout)));
  }
  auto run = config::ResolveScenario(start.preset(), start.scene(), start.faults(),
                                     start.reference(), start.options());
  if (!run.ok()) return ToGrpc(run.status());
  if (absl::Status s = CheckRunCost(run->scenario, options_); !s.ok()) return ToGrpc(s);

  // Admission before the scene is parsed (a URDF) and the simulation built: a placeholder task
  // holds a worker for the run.
  const std::string connection = context->peer();
  const auto held = connections_.TryTake(connection, 1);
  if (!held) return BusyConnection(connections_, connection, *pool_, 1);
  WorkerSlot slot;
  std::vector<std::uint64_t> ids;
  {
    std::vector<WorkerPool::Task> tasks;
    tasks.push_back([&slot] { slot.Hold(); });
    if (!pool_->TrySubmit(std::move(tasks), &ids)) return Busy(*pool_, "this call needs 1");
  }
  // Whatever happens next (a return, a throw), the slot is given back and its worker counted
  // free before the call ends.
  absl::Cleanup free_slot = [&] {
    slot.Release();
    pool_->Withdraw(ids);
    pool_->WaitDone(ids);
  };
  const auto dof = scenes::SceneDof(run->scenario.scene);
  if (!dof.ok()) return ToGrpc(dof.status());
  const int m = *dof;
  std::vector<RemoteController::DeclaredState> declared;
  for (const v1::ControlState& state : start.states()) {
    declared.push_back(
        {.name = state.name(),
         .doc = state.doc(),
         .width = state.per_joint() ? controllers::Width::kPerJoint : controllers::Width::kScalar,
         .unit = {.position = state.position_power(), .input = state.input_power(),
                  .time = state.time_power()},
         .kind = state.adaptive() ? controllers::StateKind::kAdaptive
                                  : controllers::StateKind::kDerived});
  }
  if (absl::Status s = RemoteController::CheckDeclarations(declared); !s.ok()) return ToGrpc(s);

  // Per tick: the observation goes out in one reused message (its vectors sized once), the
  // answer comes into another; RemoteController reads u straight from it.
  v1::ControlResponse observation_message;
  v1::Observation& observation = *observation_message.mutable_observation();
  for (auto* field : {observation.mutable_q(), observation.mutable_dq(), observation.mutable_q_ref(),
                      observation.mutable_dq_ref(), observation.mutable_ddq_ref()}) {
    field->Resize(m, 0.0);
  }
  v1::ControlRequest answer;
  const std::string run_id = NewRunId();
  Call call(context, [] {}, run_id);
  const CallRegistry::Registration registration(calls_, call);
  // Set once the tick timeout fired: from then on the watch thread owns the stream's writes.
  bool timed_out = false;
  double waiting_t = 0;  // t of the tick whose answer is awaited
  // Every write is watched for progress by the stall watchdog.
  const auto write = [&](const v1::ControlResponse& r) {
    call.BeginWrite();
    const bool ok = stream->Write(r);
    call.EndWrite();
    return ok;
  };
  std::string timeout_reason;
  WaitWatch watch(
      tick_timeout,
      [&] {
        timeout_reason = absl::StrFormat("the client sent no u within the tick timeout of %s s "
                                         "(tick %d, t = %.6g s)",
                                         base::Shortest(tick_timeout), observation.tick(),
                                         waiting_t);
        v1::ControlResponse r;
        v1::RunSummary& summary = *r.mutable_summary();
        summary.set_reason(v1::END_REASON_CANCELLED);
        summary.set_detail(timeout_reason);
        summary.set_end_time(waiting_t);
        const grpc::Status why = Error(grpc::StatusCode::CANCELLED, timeout_reason);
        // The summary's write is bounded: a client that reads nothing would hold it (and this
        // call) for good when no stall timeout is set. After kSummaryWriteGrace the call is
        // cancelled, which fails the write.
        std::latch grace_over(1);
        {
          grpc::Alarm grace;
          grace.Set(std::chrono::system_clock::now() + kSummaryWriteGrace, [&](bool fired) {
            if (fired) CancelWithStatus(context, why);
            grace_over.count_down();
          });
          write(r);
          grace.Cancel();
          grace_over.wait();  // the alarm's callback has run: nothing refers to this frame
        }
        // The handler's Read returns and the worker is freed; the call's status says why.
        CancelWithStatus(context, why);
      },
      // While the client thinks, or does not read, its worker slot is parked (free for other
      // runs).
      [this] { return pool_->Park(); }, [this] { pool_->Unpark(); });
  // The run's writes once its worker slot is held: one the client's window holds back parks the
  // slot like a long think does.
  const auto watched_write = [&](const v1::ControlResponse& r) {
    watch.Begin(Waiting::kWrite);
    const bool ok = write(r);
    watch.End();
    return ok;
  };
  auto remote = std::make_unique<RemoteController>(
      m, std::move(declared),
      [&](std::int64_t tick, const controllers::ControlInput& in)
          -> absl::StatusOr<RemoteController::Answer> {
        observation.set_tick(tick);
        observation.set_t(in.t);
        Fill(observation.mutable_q(), in.q);
        Fill(observation.mutable_dq(), in.dq);
        Fill(observation.mutable_q_ref(), in.q_ref);
        Fill(observation.mutable_dq_ref(), in.dq_ref);
        Fill(observation.mutable_ddq_ref(), in.ddq_ref);
        if (!watched_write(observation_message)) {
          return absl::CancelledError(absl::StrCat("the stream broke at tick ", tick));
        }
        waiting_t = in.t;
        watch.Begin(Waiting::kAnswer);
        const bool got = stream->Read(&answer);
        if (!watch.End()) {
          timed_out = true;
          return absl::DeadlineExceededError(timeout_reason);
        }
        if (!got && !stream->parse_error().ok()) return stream->parse_error();
        if (!got) {
          return absl::CancelledError(absl::StrFormat(
              "the client ended its stream at tick %d (t = %.6g s)", tick, in.t));
        }
        if (!answer.has_action()) {
          return absl::InvalidArgumentError(absl::StrCat(
              "action: expected a ControlAction answering tick ", tick, ", got a ControlStart"));
        }
        // The lockstep: one answer per observation, in order. An answer for another tick
        // (twice, stale, early or ahead) would be applied to a tick it was not computed for.
        if (const std::int64_t echoed = answer.action().tick(); echoed != tick) {
          return base::Check::Invalid(
              base::FieldPath().Field("action").Field("tick"),
              absl::StrCat("must be ", tick, " (the latest Observation's tick), got ", echoed,
                           echoed < tick ? ": an answer to an earlier tick (sent twice, or stale)"
                                         : ": an answer to a tick not observed yet (sent ahead)",
                           absl::StrFormat(" (t = %.6g s)", in.t)));
        }
        const auto& u = answer.action().u();
        const auto& states = answer.action().states();
        return RemoteController::Answer{
            .u = std::span<const double>(u.data(), static_cast<std::size_t>(u.size())),
            .states =
                std::span<const double>(states.data(), static_cast<std::size_t>(states.size()))};
      });
  RemoteController* law = remote.get();
  const std::string label = start.label().empty() ? "client" : start.label();

  auto job = BuildJob(PlannedRun{*std::move(run), label, base::FieldPath().Field("controller"),
                                 std::move(remote)},
                      run_id, Stopping(context));
  if (!job.ok()) return BuildFailure(job.status());
  // The client is the controller: the resolved scenario names none. The store keeps no Control
  // run (its law is the client's; docs/choices.md).
  job->header.mutable_scenario()->clear_controller();
  job->header.clear_stored_run_id();

  v1::ControlResponse message;
  *message.mutable_header() = std::move(job->header);
  bool open = write(message);
  const auto stopping = [&] { return cancel_all_.load() || context->IsCancelled(); };
  bool holds_worker = false;  // the placeholder runs: only then may the slot park
  {
    std::unique_lock lock(slot.mu);
    while (open && !slot.started) {
      slot.cv.wait_for(lock, std::chrono::milliseconds(50));
      if (!slot.started && stopping()) {
        lock.unlock();
        if (pool_->Withdraw(ids) == 1) open = false;  // never started: nothing holds a worker
        lock.lock();
      }
    }
    holds_worker = slot.started;
  }

  const scenarios::Scenario& s = job->sim->scenario();
  const bool summary_only = start.summary_only();
  spdlog::info("run {} start: preset={} controller=client label={} steps={} dt={} samples={} "
               "tick_timeout={}s",
               job->run_id, s.name.empty() ? "(inline)" : s.name, label, job->sim->total_steps(),
               s.options.dt, summary_only ? 0 : job->sim->expected_samples(), tick_timeout);
  sim::RunResult result;
  absl::Status failure;
  if (!open || stopping()) {
    result.reason = sim::EndReason::kCancelled;
  } else {
    // Checked every physics step: a refused or missing answer ends the run at that tick. The
    // client's own cancel only every kPollSteps: the sync API's IsCancelled plucks the call's
    // completion queue, a contended lock (one futex per physics step, ~14 us of the ~15.5 us
    // per step between a 1 kHz law's ticks); a reset client also fails the next tick's Read.
    std::int64_t polls = 0;
    const std::function<bool()> cancelled = [&] {
      return law->failed() || cancel_all_.load() ||
             (++polls % kPollSteps == 0 && context->IsCancelled());
    };
    std::int64_t delivered = 0, delivered_tail = 0;  // regular and divergence-tail samples
    ChunkSink sink(
        job->sim->signals(), job->chunk_samples,
        [&](v1::SampleChunk chunk) {
          const std::int64_t n = chunk.sample_count();
          const bool chunk_is_tail = chunk.divergence_tail();
          *message.mutable_chunk() = std::move(chunk);
          if (!watched_write(message)) return false;
          (chunk_is_tail ? delivered_tail : delivered) += n;
          return true;
        },
        cancelled);
    // A throw inside the run (run_hook_ stands for one) ends the call INTERNAL.
    failure = Contained(run_id, [&] {
      if (run_hook_) run_hook_(run_id);
      result = job->sim->Run(summary_only ? nullptr : &sink, cancelled, 1);
      if (!summary_only) {
        // Every end path (completed, diverged, cancelled by shutdown) sends what was recorded
        // before the summary, and the summary counts what was sent.
        sink.Flush();
        result.samples = delivered;
        result.tail_samples = delivered_tail;
      }
    });
  }
  if (!failure.ok()) return ToGrpc(failure);
  if (result.reason == sim::EndReason::kCancelled && result.detail.empty()) {
    result.detail = law->failed() ? std::string(law->status().message()) : CancelDetail(call);
  }
  if (!timed_out) {
    *message.mutable_summary() = config::SummaryToProto(result);
    if (holds_worker) {
      watched_write(message);
    } else {
      write(message);
    }
  }
  spdlog::info("run {} end: controller=client label={} reason={} ticks={} steps={} samples={} "
               "wall={:.3f}s{}",
               job->run_id, label, sim::EndReasonName(result.reason), law->ticks(), result.steps,
               result.samples, result.wall_time_s,
               result.detail.empty() ? "" : absl::StrCat(" (", result.detail, ")"));

  if (law->failed()) {
    const absl::Status& why = law->status();
    if (absl::IsInvalidArgument(why)) return ToGrpc(why);
    return Error(grpc::StatusCode::CANCELLED, std::string(why.message()));
  }
  return EndStatus(call, context);
}

}  // namespace armbench::server
