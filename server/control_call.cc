// The Control RPC's reactor (server/control_call.h).
//
// A call goes through three phases. On gRPC's threads: the ControlStart is read (its deadline a
// grpc::Alarm), checked (sizes, then costs) and admitted onto the worker pool (the connection's
// share, then a slot) before anything is built. On the pool: the run is built, its header
// written, and the simulation begun (sim::Simulation::Begin). It advances until a tick whose
// law, the client, has not answered yet (RemoteController::ready); the tick's observation goes
// out and the answer's read is posted. The thread on which the answer arrives (OnReadDone)
// takes the steps to the next tick itself when they are at most kInlineSteps, and hands that
// tick's observation out: a lockstep tick is one wake-up of one thread. Longer stretches, a
// parked slot, the tick timeout and the end are the worker's, which holds its pool slot all
// along (it waits meanwhile, so --workers still bounds the simulations computing at once). The
// pool then counts the worker free and the call ends (WorkerPool's `after`), so a client that
// sees its call end finds its slot free.
//
// Writes (header, chunks, observations, summary) go out in order from one queue, the next on
// each OnWriteDone; the worker waits for the queue to drain where a Simulate's run would wait
// for its stream, and a gRPC thread never waits. A wait on the client that lasts parks the
// worker slot (server/worker_pool.h): an answer awaited kAnswerParkAfter, a write its receive
// window holds back kWriteParkAfter. The tick timeout is the answer's deadline; the stall
// watchdog (server/call_registry.h) watches the writes' progress as for every stream.

#include "server/control_call.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <limits>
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

  // Who may advance the simulation (sim::Simulation::Advance). The worker begins it; from the
  // first tick on, the thread that receives an answer (OnReadDone, a gRPC thread) advances the
  // run to the next tick itself when that is near, and writes its observation: a lockstep tick
  // then costs no hand-off between threads. The worker keeps its pool slot meanwhile (it waits,
  // so --workers still bounds what computes), and takes the run back for long stretches,
  // parking, the tick timeout, and the end.
  enum class Owner {
    kWorker,          // the pool's worker
    kInline,          // a gRPC thread, inside OnReadDone
    kAwaitingAnswer,  // nobody: an observation is out; its answer's OnReadDone decides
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
  // The run's steps on the worker, from Begin() to the end of its loop: advances, hands the
  // ticks' observations out, and waits while others advance it.
  absl::Status AdvanceOnWorker(sim::Simulation& sim);
  // On the thread that owns the run, which Advance() stopped at a tick: writes its observation
  // and posts the answer's read. Returns true when the answer came meanwhile (the caller goes
  // on); else the run is left kAwaitingAnswer.
  bool HandOutObservation(sim::Simulation& sim);
  // OnReadDone's part once it owns the run: advance to the next tick if it is within
  // kInlineSteps, else (or at the end) give the run back to the worker.
  void AdvanceInline();
  // The worker waits until the run is its own again, parking its slot while the client thinks
  // and keeping the tick timeout (on which it takes the run back, timed_out_ set).
  void AwaitRunBack();
  // One tick's exchange (RemoteController's), by the run's owner once the answer is in.
  absl::StatusOr<RemoteController::Answer> Exchange(std::int64_t tick,
                                                    const controllers::ControlInput& in);
  // Queues `message` for writing (written in order, one at a time, on OnWriteDone).
  void Send(const v1::ControlResponse& message);
  // Worker only: waits until every queued write completed (parking after kWriteParkAfter,
  // giving up at `deadline`): true when the client took them. `timed_out` (may be null) says
  // the deadline came.
  bool Drain(Clock::time_point deadline, bool* timed_out = nullptr);
  // Send, then (on the worker) Drain.
  bool Write(const v1::ControlResponse& message, Clock::time_point deadline,
             bool* timed_out = nullptr);
  // Waits under `lock` until `done`, parking the worker slot after `park_after` (resumed before
  // returning); false once `deadline` came first.
  template <class Done>
  bool Await(std::unique_lock<std::mutex>& lock, Done done, Clock::duration park_after,
             Clock::time_point deadline);
  // The worker's slot given back (WorkerPool::Park) and taken again (Unpark, waiting for a free
  // worker), with mu_ (held by `lock`) released meanwhile.
  bool ParkOffLock(std::unique_lock<std::mutex>& lock);
  void UnparkOffLock(std::unique_lock<std::mutex>& lock);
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

  // The run's: the worker's, and the owner's (Owner) while it advances the run.
  std::optional<ConnectionQuota::Hold> held_;
  std::string run_id_;
  std::optional<Call> call_;
  grpc::Status end_status_;     // what `after` ends the call with
  v1::ControlResponse observation_message_;  // reused every tick (vectors sized once)
  v1::ControlRequest answer_;
  std::string timeout_reason_;  // set once the tick timeout came
  RemoteController* law_{nullptr};
  sim::Simulation* sim_{nullptr};  // the run's, while it runs
  bool inline_now_{false};         // the owner advancing is a gRPC thread (Send, don't Drain)
  std::int64_t delivered_{0}, delivered_tail_{0};  // regular and divergence-tail samples sent
  absl::Status inline_failure_;    // a throw inside an inline Advance (the worker reports it)

  std::mutex mu_;  // guards owner_ and the stream's state below
  std::condition_variable cv_;  // the run came back to the worker, or the writes drained
  Owner owner_{Owner::kWorker};
  bool parked_{false};           // the worker gave its slot back while the client thinks
  bool timed_out_{false};        // the worker took the run back at the tick timeout
  // The run came back to the worker still at the tick it awaited (not past it, inline).
  bool worker_resumes_at_tick_{false};
  Clock::time_point answer_awaited_since_;  // the last observation's hand-out
  std::deque<grpc::ByteBuffer> outbox_;     // writes queued behind the one in flight
  grpc::ByteBuffer writing_bytes_;          // the write in flight (owned until OnWriteDone)
  bool writing_{false};
  bool write_ok_{true};
  bool wake_on_drain_{false};  // the worker waits for the writes (Drain)
  bool ended_{false};          // End() came: no write starts any more
  bool wake_on_hand_out_{false};  // the worker waits for an inline stretch to end
  grpc::ByteBuffer in_bytes_;  // the read in flight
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
  bool advance_here = false, wake = false;
  {
    std::lock_guard lock(mu_);
    read_pending_ = false;
    read_ok_ = ok;
    if (owner_ == Owner::kAwaitingAnswer) {
      // A parked worker must take its slot back before anything computes; a failed read is
      // the worker's to report; a cancel ends on the worker.
      // And a client that answers without reading holds the writes back: the worker drains
      // them (parking) before the run goes on.
      advance_here = ok && !parked_ && !Stopping() && outbox_.empty();
      owner_ = advance_here ? Owner::kInline : Owner::kWorker;
      wake = !advance_here;
      worker_resumes_at_tick_ = !advance_here;
    }
    // Otherwise its owner is handing the observation out: it sees the answer in.
  }
  if (wake) cv_.notify_one();
  if (advance_here) AdvanceInline();
}

void ControlCall::OnWriteDone(bool ok) {
  if (call_) call_->EndWrite();
  bool next = false, wake = false;
  {
    std::lock_guard lock(mu_);
    write_ok_ = write_ok_ && ok;
    if (ok && !outbox_.empty() && !ended_) {
      writing_bytes_ = std::move(outbox_.front());
      outbox_.pop_front();
      next = true;
    } else {
      outbox_.clear();  // a broken stream takes nothing more
      writing_ = false;
      wake = wake_on_drain_;
    }
  }
  if (next) {
    call_->BeginWrite();  // watched for progress by the stall watchdog
    StartWrite(&writing_bytes_);
  }
  if (wake) cv_.notify_one();
}

void ControlCall::Send(const v1::ControlResponse& message) {
  grpc::ByteBuffer bytes;
  bool own_buffer = false;
  grpc::SerializationTraits<v1::ControlResponse>::Serialize(message, &bytes, &own_buffer);
  {
    std::lock_guard lock(mu_);
    if (!write_ok_ || ended_) return;  // the stream broke: Drain and the exchange say so
    if (writing_) {
      outbox_.push_back(std::move(bytes));
      return;
    }
    writing_ = true;
    writing_bytes_ = std::move(bytes);
  }
  call_->BeginWrite();
  StartWrite(&writing_bytes_);
}

bool ControlCall::Drain(Clock::time_point deadline, bool* timed_out) {
  std::unique_lock lock(mu_);
  wake_on_drain_ = true;
  const bool in_time = Await(lock, [this] { return !writing_; }, kWriteParkAfter, deadline);
  wake_on_drain_ = false;
  if (timed_out != nullptr) *timed_out = !in_time;
  return in_time && write_ok_;
}

bool ControlCall::Write(const v1::ControlResponse& message, Clock::time_point deadline,
                        bool* timed_out) {
  Send(message);
  if (inline_now_) {  // a gRPC thread may not wait: the queue holds it (one tick's worth)
    std::lock_guard lock(mu_);
    return write_ok_;
  }
  return Drain(deadline, timed_out);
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
      parked = ParkOffLock(lock);
    }
  }
  if (parked) UnparkOffLock(lock);
  return in_time;
}

bool ControlCall::ParkOffLock(std::unique_lock<std::mutex>& lock) {
  parked_ = true;  // from here no answer is taken inline: nothing computes on a parked slot
  lock.unlock();
  const bool parked = deps_.pool.Park();  // never blocks; false: the parking places are full
  lock.lock();
  parked_ = parked;
  return parked;
}

void ControlCall::UnparkOffLock(std::unique_lock<std::mutex>& lock) {
  lock.unlock();
  deps_.pool.Unpark();  // waits for a free worker
  lock.lock();
  parked_ = false;
}

bool ControlCall::HandOutObservation(sim::Simulation& sim) {
  const controllers::ControlInput in = sim.awaited_input();
  v1::Observation& observation = *observation_message_.mutable_observation();
  observation.set_tick(law_->ticks());
  observation.set_t(in.t);
  Fill(observation.mutable_q(), in.q);
  Fill(observation.mutable_dq(), in.dq);
  Fill(observation.mutable_q_ref(), in.q_ref);
  Fill(observation.mutable_dq_ref(), in.dq_ref);
  Fill(observation.mutable_ddq_ref(), in.ddq_ref);
  // The answer's read is posted with the observation's write: it may come in while the write's
  // completion is still on its way, or before this thread lets go of the run.
  Send(observation_message_);
  {
    std::lock_guard lock(mu_);
    read_pending_ = true;
  }
  StartRead(&in_bytes_);
  bool wake = false;
  {
    std::lock_guard lock(mu_);
    if (!read_pending_) return true;
    owner_ = Owner::kAwaitingAnswer;
    answer_awaited_since_ = Clock::now();
    wake = std::exchange(wake_on_hand_out_, false);
  }
  // From here the run is the answer's: this thread touches none of it.
  if (wake) cv_.notify_one();
  return false;
}

void ControlCall::AdvanceInline() {
  // Far enough for a 1 kHz law at dt = 1e-5 (100 steps, about 0.2 ms) to stay on the thread
  // that got its answer; a longer stretch would hold one of gRPC's few callback threads.
  constexpr std::int64_t kInlineSteps = 256;
  inline_now_ = true;
  bool at_tick = false;
  for (;;) {
    law_->AnswerArrived();
    sim::Simulation::Progress progress = sim::Simulation::Progress::kEnded;
    const absl::Status failure =
        Contained(run_id_, [&] { progress = sim_->Advance(kInlineSteps); });
    if (!failure.ok()) inline_failure_ = failure;
    if (!failure.ok() || progress != sim::Simulation::Progress::kAwaitingLaw) break;
    if (!HandOutObservation(*sim_)) return;  // the run is no longer this thread's
    // The answer came while the observation went out: go on, unless writes are queued.
    std::lock_guard lock(mu_);
    if (!outbox_.empty()) {
      at_tick = true;
      break;
    }
  }
  inline_now_ = false;
  {
    std::lock_guard lock(mu_);
    owner_ = Owner::kWorker;
    // Past the tick (the run ended, or the stretch is long), or at it with writes to drain.
    worker_resumes_at_tick_ = at_tick;
  }
  cv_.notify_one();
}

void ControlCall::AwaitRunBack() {
  std::unique_lock lock(mu_);
  const auto tick_timeout = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(checked_.tick_timeout));
  bool parked = false;
  while (owner_ != Owner::kWorker) {
    if (owner_ == Owner::kInline) {
      // A gRPC thread advances the run (for at most kInlineSteps): it says when it hands the
      // next observation out or gives the run back.
      wake_on_hand_out_ = true;
      cv_.wait(lock, [this] { return owner_ != Owner::kInline; });
      wake_on_hand_out_ = false;
      continue;
    }
    // Awaiting an answer. Ticks answered meanwhile (inline) move `since` on without waking this
    // thread: it wakes at the deadlines of the tick it saw, and sleeps on to the new ones. A
    // write the client's window holds back parks the slot after kWriteParkAfter, a client that
    // thinks after kAnswerParkAfter; the tick timeout counts from the observation's hand-out.
    const Clock::time_point since = answer_awaited_since_;
    const Clock::time_point park_at = since + (writing_ ? Clock::duration(kWriteParkAfter)
                                                        : Clock::duration(kAnswerParkAfter));
    const Clock::time_point deadline = since + tick_timeout;
    const Clock::time_point wake_at = parked ? deadline : std::min(park_at, deadline);
    if (cv_.wait_until(lock, wake_at, [this] { return owner_ != Owner::kAwaitingAnswer; })) {
      continue;
    }
    if (answer_awaited_since_ != since) continue;  // a later tick's wait: its own deadlines
    const Clock::time_point now = Clock::now();
    if (now >= deadline) {
      if (writing_) {
        // The client has not taken the observation: the stall watchdog judges a write. Its
        // tick timeout starts once it has.
        wake_on_drain_ = true;
        cv_.wait(lock, [this] { return !writing_ || owner_ != Owner::kAwaitingAnswer; });
        wake_on_drain_ = false;
        if (owner_ == Owner::kAwaitingAnswer) answer_awaited_since_ = Clock::now();
        continue;
      }
      timed_out_ = true;
      owner_ = Owner::kWorker;
      worker_resumes_at_tick_ = true;
      break;
    }
    if (!parked && now >= park_at) parked = ParkOffLock(lock);
  }
  if (parked) UnparkOffLock(lock);
  inline_now_ = false;  // the worker advances from here
}

absl::Status ControlCall::AdvanceOnWorker(sim::Simulation& sim) {
  for (;;) {
    const sim::Simulation::Progress progress =
        sim.Advance(std::numeric_limits<std::int64_t>::max());
    if (progress == sim::Simulation::Progress::kEnded) return absl::OkStatus();
    if (HandOutObservation(sim)) {
      law_->AnswerArrived();  // it came while the observation went out
      continue;
    }
    AwaitRunBack();
    if (!inline_failure_.ok()) return inline_failure_;
    // Writes queued inline (a client that answers without reading) are drained here, with the
    // worker's parking; a broken stream shows in the exchange.
    Drain(Clock::now() + kNoDeadline);
    bool at_tick = false;
    {
      std::lock_guard lock(mu_);
      at_tick = worker_resumes_at_tick_;
    }
    // Its answer, or its end (a failed read, a cancel, the tick timeout): the exchange says
    // which. Otherwise an inline stretch took the run on from the tick.
    if (at_tick) law_->AnswerArrived();
  }
}

absl::StatusOr<RemoteController::Answer> ControlCall::Exchange(
    std::int64_t tick, const controllers::ControlInput& in) {
  bool written = false, got = false, late = false;
  {
    std::lock_guard lock(mu_);
    written = write_ok_;
    got = read_ok_;
    late = timed_out_;
  }
  if (late) return TimeOut(tick, in.t);
  if (!written) return absl::CancelledError(absl::StrCat("the stream broke at tick ", tick));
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
    wake_on_drain_ = true;
    cv_.wait(lock, [this] { return !writing_; });
    wake_on_drain_ = false;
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
    // A run that ended without its summary (a throw) may leave writes queued: none starts
    // after Finish.
    outbox_.clear();
    ended_ = true;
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
  absl::Status failure, thrown_inline;
  if (!open || Stopping()) {
    result.reason = sim::EndReason::kCancelled;
  } else {
    // Checked every physics step: a refused or missing answer ends the run at that tick, a
    // cancel (the client's, the watchdog's, shutdown's) within a step; three loads, no lock.
    const std::function<bool()> cancelled = [this] { return law_->failed() || Stopping(); };
    ChunkSink sink(
        job->sim->signals(), job->chunk_samples,
        [&](v1::SampleChunk chunk) {
          const std::int64_t n = chunk.sample_count();
          const bool chunk_is_tail = chunk.divergence_tail();
          v1::ControlResponse out;
          *out.mutable_chunk() = std::move(chunk);
          if (!Write(out, Clock::now() + kNoDeadline)) return false;
          (chunk_is_tail ? delivered_tail_ : delivered_) += n;
          return true;
        },
        cancelled);
    // A throw inside the run (run_hook_ stands for one) ends the call INTERNAL.
    failure = Contained(run_id_, [&] {
      if (deps_.run_hook) deps_.run_hook(run_id_);
      sim_ = job->sim.get();
      job->sim->Begin(summary_only ? nullptr : &sink, cancelled, 1);
      if (absl::Status thrown = AdvanceOnWorker(*job->sim); !thrown.ok()) {
        thrown_inline = std::move(thrown);  // the run's state is not to be trusted
        return;
      }
      result = job->sim->Finish();
      if (!summary_only) {
        // Every end path (completed, diverged, cancelled by shutdown) sends what was recorded
        // before the summary, and the summary counts what was sent.
        sink.Flush();
        result.samples = delivered_;
        result.tail_samples = delivered_tail_;
      }
    });
  }
  if (failure.ok()) failure = thrown_inline;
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
