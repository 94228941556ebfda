#include "client/study_runner.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "client/connection.h"
#include "client/stream_check.h"

namespace armbench::client {
namespace {

// The calls in flight, so that an interrupt can cancel them.
class LiveCalls {
 public:
  void Add(grpc::ClientContext* c) {
    std::lock_guard lock(mu_);
    contexts_.insert(c);
  }
  void Remove(grpc::ClientContext* c) {
    std::lock_guard lock(mu_);
    contexts_.erase(c);
  }
  void CancelAll() {
    std::lock_guard lock(mu_);
    for (grpc::ClientContext* c : contexts_) c->TryCancel();
  }

 private:
  std::mutex mu_;
  std::set<grpc::ClientContext*> contexts_;
};

}  // namespace

bool Retryable(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::UNAVAILABLE:         // the replica died or is shutting down
    case grpc::StatusCode::RESOURCE_EXHAUSTED:  // busy now (a limit would fail every retry, too)
    case grpc::StatusCode::CANCELLED:           // cancelled by the server (shutdown, stall)
    case grpc::StatusCode::DEADLINE_EXCEEDED:
    case grpc::StatusCode::ABORTED:
    case grpc::StatusCode::INTERNAL:
    case grpc::StatusCode::UNKNOWN: return true;
    default: return false;
  }
}

namespace {

// One sweep: its calls, run by options.concurrency callers, each call retried with its runs
// not yet answered until all are; the first failure stops every caller.
class Sweep {
 public:
  Sweep(v1::ArmBench::StubInterface& stub, const std::vector<v1::SweepRun>& runs,
        const SweepOptions& options, const SweepResultFn& on_result)
      : stub_(stub),
        runs_(runs),
        options_(options),
        on_result_(on_result),
        per_call_(static_cast<std::size_t>(options.runs_per_call)),
        calls_((runs.size() + per_call_ - 1) / per_call_) {}

  absl::Status Run() {
    {
      std::vector<std::jthread> callers;
      const std::size_t n =
          std::min<std::size_t>(static_cast<std::size_t>(options_.concurrency), calls_);
      for (std::size_t t = 0; t < n; ++t) {
        callers.emplace_back([this] {
          while (!stop_ && !Interrupted()) {
            const std::size_t c = next_call_++;
            if (c >= calls_) return;
            RunCall(c * per_call_, std::min(runs_.size(), (c + 1) * per_call_));
          }
        });
      }
      std::jthread watcher([this](std::stop_token token) { WatchInterrupt(token); });
      for (auto& c : callers) c.join();
    }
    if (!error_.ok()) return error_;
    if (Interrupted()) return absl::CancelledError("interrupted");
    return absl::OkStatus();
  }

 private:
  // What a response answers: its run's index in `pending`, kNotAResult for a cancelled run's
  // summary, DATA_LOSS when it breaks the stream's contract.
  static constexpr std::size_t kNotAResult = static_cast<std::size_t>(-1);

  bool Interrupted() const {
    return options_.interrupted != nullptr && options_.interrupted->load();
  }

  void Fail(absl::Status status) {
    std::lock_guard lock(mu_);
    if (error_.ok()) error_ = std::move(status);
    stop_ = true;
  }

  // The interrupt watcher: cancels the calls in flight once interrupted. It polls the flag (a
  // signal handler sets it and cannot notify), but its wait ends at once when the study is
  // over: a plain sleep made every study end up to 50 ms after its last result (the 2-worker
  // benchmark lost 8% of its throughput to it).
  void WatchInterrupt(std::stop_token token) {
    std::mutex watch_mu;
    std::condition_variable_any wake;
    std::unique_lock lock(watch_mu);
    while (!token.stop_requested()) {
      if (wake.wait_for(lock, token, std::chrono::milliseconds(50),
                        [this] { return Interrupted(); })) {
        live_.CancelAll();
        return;
      }
    }
  }

  // One call: its runs [begin, end), retried with the unanswered ones until all are answered.
  void RunCall(std::size_t begin, std::size_t end) {
    std::vector<std::size_t> pending;
    for (std::size_t i = begin; i < end; ++i) pending.push_back(i);
    auto backoff = options_.first_backoff;
    for (int attempt = 1; !pending.empty(); ++attempt) {
      if (stop_ || Interrupted()) return;
      std::vector<bool> answered(pending.size(), false);
      const grpc::Status status = Attempt(pending, attempt, answered);
      std::vector<std::size_t> still;
      for (std::size_t k = 0; k < pending.size(); ++k) {
        if (!answered[k]) still.push_back(pending[k]);
      }
      pending = std::move(still);
      if (pending.empty() || stop_ || Interrupted()) return;
      if (!WorthAnotherAttempt(status, attempt, pending)) return;
      // Back off (interruptibly), then the channel picks the next replica.
      const auto until = std::chrono::steady_clock::now() + backoff;
      while (std::chrono::steady_clock::now() < until && !stop_ && !Interrupted()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      backoff = std::min<std::chrono::milliseconds>(backoff * 2, std::chrono::seconds(5));
    }
  }

  // One attempt at the runs `pending`: each result checked and handed on as it arrives
  // (`answered` marks its run); the call's status.
  grpc::Status Attempt(const std::vector<std::size_t>& pending, int attempt,
                       std::vector<bool>& answered) {
    v1::SweepRequest request;
    for (std::size_t i : pending) *request.add_runs() = runs_[i];
    if (options_.stats != nullptr) {
      ++options_.stats->calls;
      if (attempt > 1) ++options_.stats->retries;
    }
    grpc::ClientContext context;
    live_.Add(&context);
    if (Interrupted()) context.TryCancel();
    auto reader = stub_.Sweep(&context, request);
    v1::SweepResponse response;
    while (reader->Read(&response)) {
      // What the server sent is checked before it is recorded (client/stream_check.h); a
      // violation fails the study (no retry: the server would send it again).
      const absl::StatusOr<std::size_t> k = Answers(response, pending, answered);
      if (!k.ok()) {
        Fail(k.status());
        context.TryCancel();
        break;
      }
      if (*k == kNotAResult) continue;
      answered[*k] = true;
      std::lock_guard lock(mu_);
      if (absl::Status s = on_result_(response); !s.ok()) {
        if (error_.ok()) error_ = s;
        stop_ = true;
      }
    }
    const grpc::Status status = reader->Finish();
    live_.Remove(&context);
    return status;
  }

  absl::StatusOr<std::size_t> Answers(const v1::SweepResponse& response,
                                      const std::vector<std::size_t>& pending,
                                      const std::vector<bool>& answered) const {
    if (absl::Status violation = StreamCheck::SweepResult(response); !violation.ok()) {
      return violation;
    }
    if (response.summary().reason() == v1::END_REASON_CANCELLED) return kNotAResult;
    std::size_t k = 0;
    while (k < pending.size() && (runs_[pending[k]].point() != response.point() ||
                                  runs_[pending[k]].variant() != response.variant())) {
      ++k;
    }
    const auto sent = [&response](const char* what, const char* after) {
      return absl::DataLossError(absl::StrCat("the server sent ", what, " of point ",
                                              response.point(), " (\"",
                                              absl::CHexEscape(response.variant()), "\")", after));
    };
    if (k == pending.size()) return sent("a result", ", which the call did not ask for");
    if (answered[k]) return sent("a second result", "");
    return k;
  }

  // After an attempt that left `pending` unanswered: whether to try again (the sweep fails
  // otherwise).
  bool WorthAnotherAttempt(const grpc::Status& status, int attempt,
                           const std::vector<std::size_t>& pending) {
    if (status.ok()) {
      // Answered with cancelled runs (a server shutting down without an error): retry them.
    } else if (!Retryable(status.error_code()) ||
               (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED &&
                !absl::StartsWith(status.error_message(), "server busy"))) {
      // (A request over a server limit fails on every replica; only "busy" passes.)
      Fail(RpcError(status, "the server"));
      return false;
    }
    if (attempt >= options_.max_attempts) {
      Fail(absl::UnavailableError(absl::StrCat(
          "point ", runs_[pending.front()].point(), " (", runs_[pending.front()].variant(),
          ") failed ", attempt, " times; last: ",
          status.ok() ? "cancelled by the server" : DescribeRpcError(status, "the server"))));
      return false;
    }
    return true;
  }

  v1::ArmBench::StubInterface& stub_;
  const std::vector<v1::SweepRun>& runs_;
  const SweepOptions& options_;
  const SweepResultFn& on_result_;
  const std::size_t per_call_;
  const std::size_t calls_;
  std::atomic<std::size_t> next_call_{0};
  std::atomic<bool> stop_{false};
  std::mutex mu_;  // guards error_ and on_result_
  absl::Status error_;
  LiveCalls live_;
};

}  // namespace

absl::Status SweepOptions::Validate() const {
  const base::FieldPath root;
  if (absl::Status s = base::Check::AtLeast(root.Field("concurrency"), concurrency, 1); !s.ok()) {
    return s;
  }
  if (absl::Status s = base::Check::AtLeast(root.Field("runs_per_call"), runs_per_call, 1);
      !s.ok()) {
    return s;
  }
  return base::Check::AtLeast(root.Field("max_attempts"), max_attempts, 1);
}

absl::Status RunSweep(v1::ArmBench::StubInterface& stub, const std::vector<v1::SweepRun>& runs,
                      const SweepOptions& options, const SweepResultFn& on_result) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  return Sweep(stub, runs, options, on_result).Run();
}

}  // namespace armbench::client
