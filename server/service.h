#pragma once
// The armbench.v1.ArmBench service: validation, admission, runs on the worker pool, streaming.
//
// Split by job: server/status.* (statuses), server/call_registry.* (live calls, stall watchdog),
// server/run_header.* (a run's header), server/request_limits.* (size and cost bounds),
// server/request_parsing.* (requests parsed with field-named errors), server/streaming.cc (runs
// and their stream), this file's .cc (the handlers).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "armbench/v1/armbench.grpc.pb.h"
#include "base/field_path.h"
#include "server/call_registry.h"
#include "server/options.h"
#include "server/request_limits.h"
#include "server/status.h"
#include "server/translate.h"
#include "server/worker_pool.h"

namespace armbench::server {

/// Sync-API service. A call is validated on its handler thread (sizes before anything is
/// resolved, costs before admission), admitted onto the worker pool (all of a Compare's runs or
/// none; beyond workers + max_queue: RESOURCE_EXHAUSTED at once) before any simulation is
/// built, and streamed by the handler thread alone while the runs fill a bounded queue.
class Service final : public v1::ArmBench::Service {
 public:
  explicit Service(const ServerOptions& options);
  ~Service() override;

  grpc::Status ListPresets(grpc::ServerContext* context, const v1::ListPresetsRequest* request,
                           v1::ListPresetsResponse* response) override;
  grpc::Status ListControllers(grpc::ServerContext* context,
                               const v1::ListControllersRequest* request,
                               v1::ListControllersResponse* response) override;
  grpc::Status Simulate(grpc::ServerContext* context, const v1::SimulateRequest* request,
                        grpc::ServerWriter<v1::SimulateResponse>* writer) override;
  grpc::Status Compare(grpc::ServerContext* context, const v1::CompareRequest* request,
                       grpc::ServerWriter<v1::CompareResponse>* writer) override;

  /// New calls are refused with UNAVAILABLE from now on.
  void BeginDrain();
  /// Every admitted run stops within one chunk; a stream whose client reads still gets its
  /// samples, its summaries and ends with UNAVAILABLE.
  void CancelAll();
  /// Every live call is cancelled outright (ServerContext::TryCancel) and its queue closed, so
  /// its runs and its writer return even when the client has stopped reading. Calls that
  /// start later are aborted as they register.
  void AbortAll();
  /// Waits until no call is live and no run admitted, or `deadline`; true when idle.
  bool WaitIdle(std::chrono::steady_clock::time_point deadline) const;
  /// Streaming calls in progress.
  int live_calls() const;

  const WorkerPool& pool() const { return pool_; }
  const CallRegistry& calls() const { return calls_; }

  /// Test-only: called on the worker at the start of every run with its run id (a throw from
  /// it stands for any failure inside a run, e.g. bad_alloc on a chunk). Set before serving.
  using RunHook = std::function<void(const std::string& run_id)>;
  void SetRunHookForTesting(RunHook hook) { run_hook_ = std::move(hook); }

  /// A run resolved and checked, not built yet.
  struct PlannedRun {
    ResolvedRun run;
    std::string label;
    base::FieldPath controller_path;  // the run's Controller: "controller", "runs[2].controller"
  };
  /// A built run.
  struct Job {
    std::string run_id;
    std::string label;
    std::unique_ptr<sim::Simulation> sim;
    v1::RunHeader header;
    int chunk_samples{kDefaultChunkSamples};
  };
  template <class Response>
  struct CallState;

 private:
  template <class Response, class Writer>
  grpc::Status SimulateWith(grpc::ServerContext* context, const v1::SimulateRequest& request,
                            Writer* writer);
  template <class Response, class Writer>
  grpc::Status CompareWith(grpc::ServerContext* context, const v1::CompareRequest& request,
                           Writer* writer);
  // Admission, then the simulations are built, then streamed (server/streaming.cc).
  template <class Response, class Writer>
  grpc::Status AdmitAndStream(grpc::ServerContext* context, Writer* writer,
                              std::vector<PlannedRun> planned, bool summary_only);
  absl::StatusOr<Job> BuildJob(PlannedRun planned);
  template <class Response, class Writer>
  grpc::Status Stream(grpc::ServerContext* context, Writer* writer, std::vector<Job> jobs,
                      bool summary_only, std::vector<std::uint64_t>& ids,
                      WorkerPool::Admission admission);
  template <class Response>
  void RunJob(std::size_t index, CallState<Response>& state, bool summary_only);
  // Routes Simulate, Compare and ListControllers through request_parsing (field-named errors
  // for bad UTF-8, which the generated handlers answer with INTERNAL and no message).
  void ParseRequestsHere();

  const ServerOptions options_;
  const RequestLimits limits_;
  std::atomic<bool> draining_{false};
  std::atomic<bool> cancel_all_{false};
  std::atomic<std::uint64_t> next_run_{1};
  RunHook run_hook_;
  WorkerPool pool_;       // its workers are joined before the registry goes away
  CallRegistry calls_;    // last: its watchdog stops first
};

}  // namespace armbench::server
