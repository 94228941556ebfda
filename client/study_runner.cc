#include "client/study_runner.h"

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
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

absl::Status RunSweep(v1::ArmBench::StubInterface& stub, const std::vector<v1::SweepRun>& runs,
                      const SweepOptions& options, const SweepResultFn& on_result) {
  const std::size_t per_call = static_cast<std::size_t>(std::max(1, options.runs_per_call));
  const std::size_t calls = (runs.size() + per_call - 1) / per_call;
  std::atomic<std::size_t> next_call{0};
  std::atomic<bool> stop{false};
  std::mutex mu;  // guards error and on_result
  absl::Status error;
  LiveCalls live;
  const auto interrupted = [&] {
    return options.interrupted != nullptr && options.interrupted->load();
  };
  const auto fail = [&](absl::Status status) {
    std::lock_guard lock(mu);
    if (error.ok()) error = std::move(status);
    stop = true;
  };

  // One call: its runs [begin, end), retried with the unanswered ones until all are answered.
  const auto run_call = [&](std::size_t begin, std::size_t end) {
    std::vector<std::size_t> pending;
    for (std::size_t i = begin; i < end; ++i) pending.push_back(i);
    auto backoff = options.first_backoff;
    for (int attempt = 1; !pending.empty(); ++attempt) {
      if (stop || interrupted()) return;
      v1::SweepRequest request;
      for (std::size_t i : pending) *request.add_runs() = runs[i];
      if (options.stats != nullptr) {
        ++options.stats->calls;
        if (attempt > 1) ++options.stats->retries;
      }
      grpc::ClientContext context;
      live.Add(&context);
      if (interrupted()) context.TryCancel();
      auto reader = stub.Sweep(&context, request);
      std::vector<bool> answered(pending.size(), false);
      v1::SweepResponse response;
      while (reader->Read(&response)) {
        // What the server sent is checked before it is recorded (client/stream_check.h); a
        // violation fails the study (no retry: the server would send it again).
        absl::Status violation = StreamCheck::SweepResult(response);
        if (violation.ok() && response.summary().reason() == v1::END_REASON_CANCELLED) {
          continue;  // not a result
        }
        std::size_t k = 0;
        while (violation.ok() && k < pending.size() &&
               (runs[pending[k]].point() != response.point() ||
                runs[pending[k]].variant() != response.variant())) {
          ++k;
        }
        const auto sent = [&response](const char* what, const char* after) {
          return absl::DataLossError(absl::StrCat("the server sent ", what, " of point ",
                                                  response.point(), " (\"",
                                                  absl::CHexEscape(response.variant()), "\")",
                                                  after));
        };
        if (violation.ok() && k == pending.size()) {
          violation = sent("a result", ", which the call did not ask for");
        } else if (violation.ok() && answered[k]) {
          violation = sent("a second result", "");
        }
        if (!violation.ok()) {
          fail(std::move(violation));
          context.TryCancel();
          break;
        }
        answered[k] = true;
        std::lock_guard lock(mu);
        if (absl::Status s = on_result(response); !s.ok()) {
          if (error.ok()) error = s;
          stop = true;
        }
      }
      const grpc::Status status = reader->Finish();
      live.Remove(&context);
      std::vector<std::size_t> still;
      for (std::size_t k = 0; k < pending.size(); ++k) {
        if (!answered[k]) still.push_back(pending[k]);
      }
      pending = std::move(still);
      if (pending.empty() || stop || interrupted()) return;
      if (status.ok()) {
        // Answered with cancelled runs (a server shutting down without an error): retry them.
      } else if (!Retryable(status.error_code()) ||
                 (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED &&
                  !absl::StartsWith(status.error_message(), "server busy"))) {
        // (A request over a server limit fails on every replica; only "busy" passes.)
        fail(RpcError(status, "the server"));
        return;
      }
      if (attempt >= options.max_attempts) {
        fail(absl::UnavailableError(absl::StrCat(
            "point ", runs[pending.front()].point(), " (", runs[pending.front()].variant(),
            ") failed ", attempt, " times; last: ",
            status.ok() ? "cancelled by the server" : DescribeRpcError(status, "the server"))));
        return;
      }
      // Back off (interruptibly), then the channel picks the next replica.
      const auto until = std::chrono::steady_clock::now() + backoff;
      while (std::chrono::steady_clock::now() < until && !stop && !interrupted()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      backoff = std::min<std::chrono::milliseconds>(backoff * 2, std::chrono::seconds(5));
    }
  };

  {
    std::vector<std::jthread> callers;
    const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(std::max(1, options.concurrency)), calls);
    for (std::size_t t = 0; t < n; ++t) {
      callers.emplace_back([&] {
        while (!stop && !interrupted()) {
          const std::size_t c = next_call++;
          if (c >= calls) return;
          run_call(c * per_call, std::min(runs.size(), (c + 1) * per_call));
        }
      });
    }
    // The interrupt watcher: cancels the calls in flight once interrupted. It polls the flag (a
    // signal handler sets it and cannot notify), but its wait ends at once when the study is
    // over: a plain sleep made every study end up to 50 ms after its last result (the
    // 2-worker benchmark lost 8% of its throughput to it).
    std::jthread watcher([&](std::stop_token token) {
      std::mutex watch_mu;
      std::condition_variable_any wake;
      std::unique_lock lock(watch_mu);
      while (!token.stop_requested()) {
        if (wake.wait_for(lock, token, std::chrono::milliseconds(50), interrupted)) {
          live.CancelAll();
          return;
        }
      }
    });
    for (auto& c : callers) c.join();
  }
  if (!error.ok()) return error;
  if (interrupted()) return absl::CancelledError("interrupted");
  return absl::OkStatus();
}

}  // namespace armbench::client
