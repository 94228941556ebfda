// The Control RPC's reactor (server/control_call.h).
//
// A call goes through three phases. On gRPC's threads: the ControlStart is read (its deadline a
// grpc::Alarm), checked (sizes, then costs) and admitted onto the worker pool (the connection's
// share, then a slot) before anything is built. On the pool: the run is built, its header
// written, and the simulation steps; at every control tick RemoteController's exchange writes
// the observation and reads the answer through the reactor, the worker waiting on cv_ until the
// reactor's OnWriteDone / OnReadDone. The pool then counts the worker free and the call ends
// (WorkerPool's `after`), so a client that sees its call end finds its slot free.
//
// A wait on the client that lasts parks the worker slot (server/worker_pool.h): an answer
// awaited kAnswerParkAfter, a write its receive window holds back kWriteParkAfter. The tick
// timeout is the answer's deadline; the stall watchdog (server/call_registry.h) watches the
// writes' progress as for every stream.

#include "server/control_call.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "absl/cleanup/cleanup.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "armbench/v1/armbench.grpc.pb.h"
#include "base/check.h"
#include "base/field_path.h"
#include "config/overrides.h"
#include "config/request_parsing.h"
#include "grpcpp/alarm.h"
#include "scenes/plant_factory.h"
#include "server/call_deps.h"
#include "server/chunk_sink.h"
#include "server/remote_controller.h"
#include "server/service_call.h"
#include "spdlog/spdlog.h"

namespace armbench::server {

namespace {

using Clock = std::chrono::steady_clock;

// The tick timeout when the request does not set one, and its bound [s].
constexpr double kDefaultTickTimeout = 10.0;
constexpr double kMaxTickTimeout = 600.0;

// An answer awaited this long parks the call's worker slot: a client that thinks slowly holds
// no CPU slot while ordinary requests wait. Far above a tick's usual round trip (the lockstep
// waits every tick), so a working client keeps its slot.
constexpr auto kAnswerParkAfter = std::chrono::seconds(1);
// A write held back this long by the client's receive window parks the slot too, as a
// Simulate's run parks on its full stream: a client that does not read holds no worker for
// --stall-timeout. A write that is not held back completes at once.
constexpr auto kWriteParkAfter = std::chrono::milliseconds(100);
// How long the tick timeout's summary may wait on the client before the call is cancelled.
constexpr auto kSummaryWriteGrace = std::chrono::seconds(1);
// A wait without a deadline of its own (the stall watchdog or the client's cancel ends it).
constexpr auto kNoDeadline = std::chrono::hours(24 * 365);

// Copies an Eigen vector into a repeated field sized once (no allocation per tick).
void Fill(google::protobuf::RepeatedField<double>* field, const Eigen::Ref<const Eigen::VectorXd>& v) {
  std::copy_n(v.data(), v.size(), field->mutable_data());
}

}  // namespace

class ControlCall final : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  ControlCall(const CallDeps& deps, grpc::CallbackServerContext* context);

  void OnReadDone(bool ok) override;
  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  // The checked start, from its reading to the run's admission.
  struct Start {
    v1::ControlStart received;   // as the client sent it
    v1::ControlStart with_sets;  // with its set entries applied, when it has any
    const v1::ControlStart* start{nullptr};  // received or with_sets (WithSetsApplied)
    double tick_timeout{kDefaultTickTimeout};
    std::optional<config::ResolvedRun> run;
  };

  // Holders of this object: gRPC until OnDone, the start's alarm until its callback, the run's
  // task until its `after` (or its withdrawal). The last one deletes it.
  void Ref() { holders_.fetch_add(1, std::memory_order_relaxed); }
  void Unref() {
    if (holders_.fetch_sub(1, std::memory_order_acq_rel) == 1) delete this;
  }

  // gRPC's thread: the first message, its checks, the admission; on a refusal the call ends.
  void OnStart(bool ok);
  grpc::Status CheckAndAdmit();
  // The worker's: build, header, run, summary; its end status for `after`.
  void Run();
  grpc::Status RunAdmitted();
  // One tick's exchange (RemoteController's), on the worker.
  absl::StatusOr<RemoteController::Answer> Exchange(std::int64_t tick,
                                                    const controllers::ControlInput& in);
  // Writes `message` and waits for its completion (parking after kWriteParkAfter, giving up at
  // `deadline`): true when the client took it. `timed_out` (may be null) says the deadline came.
  bool Write(const v1::ControlResponse& message, Clock::time_point deadline,
             bool* timed_out = nullptr);
  // Starts the write of `message` (none may be pending), under no lock.
  void BeginWrite(const v1::ControlResponse& message);
  // Waits under `lock` until `done`, parking the worker slot after `park_after` (resumed before
  // returning); false once `deadline` came first.
  template <class Done>
  bool Await(std::unique_lock<std::mutex>& lock, Done done, Clock::duration park_after,
             Clock::time_point deadline);
  // The tick timeout came: the summary says why; the call's end (End) cancels it with that.
  absl::Status TimeOut(std::int64_t tick, double t);
  // Ends the call, once (gRPC's rule).
  void FinishWith(grpc::Status status);
  // The run's end, on its worker once the pool counts it free: the call ends with end_status_.
  void End();
  bool Stopping() const {
    return deps_.serving.cancel_all() || cancelled_.load(std::memory_order_relaxed);
  }

  const CallDeps& deps_;
  grpc::CallbackServerContext* const context_;
  std::atomic<int> holders_{1};  // gRPC's, until OnDone

  // The start's phase (gRPC's threads).
  bool started_{false};          // the ControlStart has been read
  grpc::Alarm start_deadline_;   // no ControlStart within kDefaultTickTimeout
  std::atomic<bool> start_timed_out_{false};
  Start checked_;

  // The run's (from admission on; the worker's once it runs).
  std::optional<ConnectionQuota::Hold> held_;
  std::string run_id_;
  std::optional<Call> call_;
  grpc::Status end_status_;     // what `after` ends the call with
  v1::ControlResponse observation_message_;  // reused every tick (vectors sized once)
  v1::ControlRequest answer_;
  std::string timeout_reason_;  // set once the tick timeout came
  RemoteController* law_{nullptr};

  std::mutex mu_;  // guards the stream's pending operations and ids_ below
  std::condition_variable cv_;  // a read or a write completed, or the call was cancelled
  grpc::ByteBuffer out_bytes_;  // the write in flight (owned until OnWriteDone)
  grpc::ByteBuffer in_bytes_;   // the read in flight
  bool write_pending_{false};
  bool write_ok_{false};
  bool read_pending_{false};
  bool read_ok_{false};
  std::vector<std::uint64_t> ids_;  // the run's task, for Withdraw
  std::atomic<bool> cancelled_{false};  // OnCancel came (the client's, a cancel, the watchdog)
  std::atomic<bool> finished_{false};
};

ControlCall::ControlCall(const CallDeps& deps, grpc::CallbackServerContext* context)
    : deps_(deps), context_(context) {
  if (deps_.serving.draining()) {
    FinishWith(Unavailable());
    return;
  }
  // A client that opens the call and sends nothing must not hold it either. The cancel carries
  // the reason (TryCancel's would be gRPC's "Cancelled on the server side").
  Ref();
  start_deadline_.Set(std::chrono::system_clock::now() +
                          std::chrono::duration_cast<std::chrono::system_clock::duration>(
                              std::chrono::duration<double>(kDefaultTickTimeout)),
                      [this](bool fired) {
                        if (fired) {
                          start_timed_out_ = true;
                          CancelWithStatus(
                              context_,
                              Error(grpc::StatusCode::CANCELLED,
                                    absl::StrCat("the client sent no ControlStart within ",
                                                 base::Shortest(kDefaultTickTimeout), " s")));
                        }
                        Unref();
                      });
  StartRead(&in_bytes_);
}

void ControlCall::OnReadDone(bool ok) {
  if (!started_) {
    started_ = true;
    OnStart(ok);
    return;
  }
  {
    std::lock_guard lock(mu_);
    read_pending_ = false;
    read_ok_ = ok;
  }
  cv_.notify_one();
}

void ControlCall::OnWriteDone(bool ok) {
  if (call_) call_->EndWrite();
  {
    std::lock_guard lock(mu_);
    write_pending_ = false;
    write_ok_ = ok;
  }
  cv_.notify_one();
}

void ControlCall::OnCancel() {
  Ref();  // FinishWith may lead to OnDone before this returns
  std::vector<std::uint64_t> queued;
  {
    std::lock_guard lock(mu_);
    cancelled_ = true;
    queued = ids_;
  }
  cv_.notify_one();
  // A run still queued never starts: it gives its slot back, and the call ends here.
  if (!queued.empty() && deps_.pool.Withdraw(queued) == 1) {
    held_.reset();
    FinishWith(grpc::Status(grpc::StatusCode::CANCELLED, "cancelled"));
    Unref();  // the run's task's
  }
  Unref();
}

void ControlCall::OnDone() {
  deps_.calls.NoteCallEnded();
  Unref();
}

void ControlCall::FinishWith(grpc::Status status) {
  if (finished_.exchange(true)) return;
  Finish(std::move(status));
}

void ControlCall::OnStart(bool ok) {
  start_deadline_.Cancel();
  if (start_timed_out_) {
    FinishWith(Error(grpc::StatusCode::CANCELLED,
                     absl::StrCat("the client sent no ControlStart within ",
                                  base::Shortest(kDefaultTickTimeout), " s")));
    return;
  }
  if (!ok) {
    FinishWith(Error(grpc::StatusCode::CANCELLED,
                     "the client ended the call before its ControlStart"));
    return;
  }
  v1::ControlRequest first;
  if (absl::Status s = config::ParseRequest(in_bytes_, &first); !s.ok()) {
    FinishWith(ToGrpc(s));
    return;
  }
  in_bytes_.Clear();
  if (!first.has_start()) {
    FinishWith(Error(grpc::StatusCode::INVALID_ARGUMENT,
                     "start: the first message must be a ControlStart, got a ControlAction"));
    return;
  }
  checked_.received.Swap(first.mutable_start());
  if (grpc::Status refused = CheckAndAdmit(); !refused.ok()) FinishWith(std::move(refused));
}

grpc::Status ControlCall::CheckAndAdmit() {
  // Sizes before anything is parsed or resolved, costs before admission, admission before
  // building.
  auto with_sets = WithSetsApplied(checked_.received, deps_.limits, &checked_.with_sets);
  if (!with_sets.ok()) return ToGrpc(with_sets.status());
  checked_.start = *with_sets;
  const v1::ControlStart& start = *checked_.start;
  const double tick_timeout = start.has_tick_timeout() ? start.tick_timeout() : kDefaultTickTimeout;
  if (!(std::isfinite(tick_timeout) && tick_timeout > 0 && tick_timeout <= kMaxTickTimeout)) {
    return Error(grpc::StatusCode::INVALID_ARGUMENT,
                 absl::StrCat("tick_timeout: must be > 0 and <= ", base::Shortest(kMaxTickTimeout),
                              " s, got ", base::Shortest(tick_timeout)));
  }
  checked_.tick_timeout = tick_timeout;
  auto run = config::ResolveScenario(start.preset(), start.scene(), start.faults(),
                                     start.reference(), start.options());
  if (!run.ok()) return ToGrpc(run.status());
  if (absl::Status s = CheckRunCost(run->scenario, deps_.options); !s.ok()) return ToGrpc(s);
  checked_.run = *std::move(run);

  // Admission before the scene is parsed (a URDF) and the simulation built.
  const std::string connection = context_->peer();
  auto held = deps_.connections.TryTake(connection, 1);
  if (!held) return BusyConnection(deps_.connections, connection, deps_.pool, 1);
  held_.emplace(*std::move(held));
  run_id_ = deps_.runs.NewRunId();
  call_.emplace(context_, [] {}, run_id_);
  std::vector<std::uint64_t> ids;
  Ref();  // the run's task's, until `after` (or the withdrawal of a task that never ran)
  std::vector<WorkerPool::Task> task;
  task.emplace_back([this] { Run(); });
  if (!deps_.pool.TrySubmit(std::move(task), &ids, [this] {
        End();
        Unref();
      })) {
    held_.reset();
    Unref();
    return Busy(deps_.pool, "this call needs 1");
  }
  bool withdraw = false;
  {
    std::lock_guard lock(mu_);
    ids_ = ids;
    withdraw = cancelled_;  // OnCancel came before the ids were known
  }
  if (withdraw && deps_.pool.Withdraw(ids) == 1) {
    held_.reset();
    Unref();
    return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
  }
  return grpc::Status::OK;
}

template <class Done>
bool ControlCall::Await(std::unique_lock<std::mutex>& lock, Done done, Clock::duration park_after,
                        Clock::time_point deadline) {
  const Clock::time_point park_at = Clock::now() + park_after;
  bool park_tried = false, parked = false, in_time = true;
  while (!done()) {
    if (cv_.wait_until(lock, park_tried ? deadline : std::min(park_at, deadline), done)) break;
    const Clock::time_point now = Clock::now();
    if (now >= deadline) {
      in_time = false;
      break;
    }
    if (!park_tried && now >= park_at) {
      park_tried = true;
      lock.unlock();
      parked = deps_.pool.Park();  // never blocks; false: the parking places are full
      lock.lock();
    }
  }
  if (parked) {
    lock.unlock();
    deps_.pool.Unpark();  // waits for a free worker
    lock.lock();
  }
  return in_time;
}

void ControlCall::BeginWrite(const v1::ControlResponse& message) {
  bool own_buffer = false;
  out_bytes_.Clear();  // the last write's, completed
  grpc::SerializationTraits<v1::ControlResponse>::Serialize(message, &out_bytes_, &own_buffer);
  {
    std::lock_guard lock(mu_);
    write_pending_ = true;
  }
  call_->BeginWrite();  // watched for progress by the stall watchdog
  StartWrite(&out_bytes_);
}

bool ControlCall::Write(const v1::ControlResponse& message, Clock::time_point deadline,
                        bool* timed_out) {
  BeginWrite(message);
  std::unique_lock lock(mu_);
  const bool in_time = Await(lock, [this] { return !write_pending_; }, kWriteParkAfter, deadline);
  if (timed_out != nullptr) *timed_out = !in_time;
  return in_time && write_ok_;
}

absl::StatusOr<RemoteController::Answer> ControlCall::Exchange(
    std::int64_t tick, const controllers::ControlInput& in) {
  v1::Observation& observation = *observation_message_.mutable_observation();
  observation.set_tick(tick);
  observation.set_t(in.t);
  Fill(observation.mutable_q(), in.q);
  Fill(observation.mutable_dq(), in.dq);
  Fill(observation.mutable_q_ref(), in.q_ref);
  Fill(observation.mutable_dq_ref(), in.dq_ref);
  Fill(observation.mutable_ddq_ref(), in.ddq_ref);
  // The answer's read is posted with the observation's write: it may come in while the write's
  // completion is still on its way.
  BeginWrite(observation_message_);
  {
    std::lock_guard lock(mu_);
    read_pending_ = true;
  }
  in_bytes_.Clear();
  StartRead(&in_bytes_);
  bool answered = false, got = false;
  {
    std::unique_lock lock(mu_);
    Await(lock, [this] { return !write_pending_; }, kWriteParkAfter,
          Clock::now() + kNoDeadline);
    if (!write_ok_) {
      lock.unlock();
      return absl::CancelledError(absl::StrCat("the stream broke at tick ", tick));
    }
    answered = Await(
        lock, [this] { return !read_pending_; }, kAnswerParkAfter,
        Clock::now() + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(checked_.tick_timeout)));
    got = read_ok_;
  }
  if (!answered) return TimeOut(tick, in.t);
  if (!got) {
    return absl::CancelledError(
        absl::StrFormat("the client ended its stream at tick %d (t = %.6g s)", tick, in.t));
  }
  if (absl::Status s = config::ParseRequest(in_bytes_, &answer_); !s.ok()) return s;
  in_bytes_.Clear();
  if (!answer_.has_action()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "action: expected a ControlAction answering tick ", tick, ", got a ControlStart"));
  }
  // The lockstep: one answer per observation, in order. An answer for another tick (twice,
  // stale, early or ahead) would be applied to a tick it was not computed for.
  if (const std::int64_t echoed = answer_.action().tick(); echoed != tick) {
    return base::Check::Invalid(
        base::FieldPath().Field("action").Field("tick"),
        absl::StrCat("must be ", tick, " (the latest Observation's tick), got ", echoed,
                     echoed < tick ? ": an answer to an earlier tick (sent twice, or stale)"
                                   : ": an answer to a tick not observed yet (sent ahead)",
                     absl::StrFormat(" (t = %.6g s)", in.t)));
  }
  const auto& u = answer_.action().u();
  const auto& states = answer_.action().states();
  return RemoteController::Answer{
      .u = std::span<const double>(u.data(), static_cast<std::size_t>(u.size())),
      .states = std::span<const double>(states.data(), static_cast<std::size_t>(states.size())),
      .hold_ticks = answer_.action().hold_ticks()};
}

absl::Status ControlCall::TimeOut(std::int64_t tick, double t) {
  timeout_reason_ = absl::StrFormat(
      "the client sent no u within the tick timeout of %s s (tick %d, t = %.6g s)",
      base::Shortest(checked_.tick_timeout), tick, t);
  v1::ControlResponse r;
  v1::RunSummary& summary = *r.mutable_summary();
  summary.set_reason(v1::END_REASON_CANCELLED);
  summary.set_detail(timeout_reason_);
  summary.set_end_time(t);
  const grpc::Status why = Error(grpc::StatusCode::CANCELLED, timeout_reason_);
  // The summary's write is bounded: a client that reads nothing would hold it (and this call)
  // for good when no stall timeout is set. After kSummaryWriteGrace the call is cancelled, which
  // fails the write.
  bool late = false;
  Write(r, Clock::now() + kSummaryWriteGrace, &late);
  if (late) {
    CancelWithStatus(context_, why);
    std::unique_lock lock(mu_);
    cv_.wait(lock, [this] { return !write_pending_; });
  }
  // The answer's read is still posted: the call's end cancels it with the reason (after the
  // worker is counted free).
  return absl::DeadlineExceededError(timeout_reason_);
}

void ControlCall::Run() {
  grpc::Status status(grpc::StatusCode::INTERNAL,
                      absl::StrCat("run ", run_id_, " failed inside the server"));
  // Whatever happens (a return, a throw), the connection's share is given back, and `after`
  // ends the call. A read still posted (the tick timeout's, a broken stream's) is ended there by
  // a cancel carrying the status: the client sees its call end only once the worker is free.
  const absl::Cleanup ended = [&] {
    held_.reset();
    end_status_ = std::move(status);
  };
  status = RunAdmitted();
}

void ControlCall::End() {
  bool reading = false;
  {
    std::lock_guard lock(mu_);
    reading = read_pending_;
  }
  if (reading) {
    CancelWithStatus(context_, end_status_.ok()
                                   ? grpc::Status(grpc::StatusCode::CANCELLED, "cancelled")
                                   : end_status_);
  }
  FinishWith(std::move(end_status_));
}

grpc::Status ControlCall::RunAdmitted() {
  const CallRegistry::Registration registration(deps_.calls, *call_);
  if (Stopping()) {
    return deps_.serving.cancel_all() ? Unavailable()
                                : grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
  }
  const v1::ControlStart& start = *checked_.start;
  const auto dof = scenes::SceneDof(checked_.run->scenario.scene);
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
  v1::Observation& observation = *observation_message_.mutable_observation();
  for (auto* field : {observation.mutable_q(), observation.mutable_dq(), observation.mutable_q_ref(),
                      observation.mutable_dq_ref(), observation.mutable_ddq_ref()}) {
    field->Resize(m, 0.0);
  }
  auto remote = std::make_unique<RemoteController>(
      m, std::move(declared),
      [this](std::int64_t tick, const controllers::ControlInput& in) { return Exchange(tick, in); });
  law_ = remote.get();
  const std::string label = start.label().empty() ? "client" : start.label();
  auto job = deps_.runs.BuildJob(
      PlannedRun{*std::move(checked_.run), label, base::FieldPath().Field("controller"),
                          std::move(remote)},
      run_id_, [this] { return Stopping(); });
  if (!job.ok()) return deps_.serving.BuildFailure(job.status());
  // The client is the controller: the resolved scenario names none. The store keeps no Control
  // run (its law is the client's; docs/choices.md).
  job->header.mutable_scenario()->clear_controller();
  job->header.clear_stored_run_id();

  v1::ControlResponse message;
  *message.mutable_header() = std::move(job->header);
  const bool open = Write(message, Clock::now() + kNoDeadline);

  const scenarios::Scenario& s = job->sim->scenario();
  const bool summary_only = start.summary_only();
  spdlog::info("run {} start: preset={} controller=client label={} steps={} dt={} samples={} "
               "tick_timeout={}s",
               job->run_id, s.name.empty() ? "(inline)" : s.name, label, job->sim->total_steps(),
               s.options.dt, summary_only ? 0 : job->sim->expected_samples(),
               checked_.tick_timeout);
  sim::RunResult result;
  absl::Status failure;
  if (!open || Stopping()) {
    result.reason = sim::EndReason::kCancelled;
  } else {
    // Checked every physics step: a refused or missing answer ends the run at that tick, a
    // cancel (the client's, the watchdog's, shutdown's) within a step; three loads, no lock.
    const std::function<bool()> cancelled = [this] { return law_->failed() || Stopping(); };
    std::int64_t delivered = 0, delivered_tail = 0;  // regular and divergence-tail samples
    ChunkSink sink(
        job->sim->signals(), job->chunk_samples,
        [&](v1::SampleChunk chunk) {
          const std::int64_t n = chunk.sample_count();
          const bool chunk_is_tail = chunk.divergence_tail();
          *message.mutable_chunk() = std::move(chunk);
          if (!Write(message, Clock::now() + kNoDeadline)) return false;
          (chunk_is_tail ? delivered_tail : delivered) += n;
          return true;
        },
        cancelled);
    // A throw inside the run (run_hook_ stands for one) ends the call INTERNAL.
    failure = Contained(run_id_, [&] {
      if (deps_.run_hook) deps_.run_hook(run_id_);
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
    result.detail =
        law_->failed() ? std::string(law_->status().message()) : deps_.serving.CancelDetail(*call_);
  }
  if (timeout_reason_.empty()) {
    *message.mutable_summary() = config::SummaryToProto(result);
    Write(message, Clock::now() + kNoDeadline);
  }
  spdlog::info("run {} end: controller=client label={} reason={} ticks={} steps={} samples={} "
               "wall={:.3f}s{}",
               job->run_id, label, sim::EndReasonName(result.reason), law_->ticks(), result.steps,
               result.samples, result.wall_time_s,
               result.detail.empty() ? "" : absl::StrCat(" (", result.detail, ")"));

  if (law_->failed()) {
    const absl::Status& why = law_->status();
    if (absl::IsInvalidArgument(why)) return ToGrpc(why);
    return Error(grpc::StatusCode::CANCELLED, std::string(why.message()));
  }
  return deps_.serving.EndStatus(*call_, context_);
}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* StartControlCall(
    const CallDeps& deps, grpc::CallbackServerContext* context) {
  return new ControlCall(deps, context);
}

}  // namespace armbench::server
