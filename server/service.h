#pragma once
// The armbench.v1.ArmBench service: validation, admission, runs on the worker pool, streaming.
//
// Split by job: server/status.* (statuses), server/call_registry.* (live calls, stall watchdog),
// server/run_header.* (a run's header), server/request_limits.* (size and cost bounds),
// config/request_parsing.* (requests parsed with field-named errors), server/streaming.cc (runs
// and their stream), this file's .cc (the handlers of Simulate, Compare and the lists), and one
// file per newer call: server/sweep_call.cc, server/stability_call.cc, server/control_call.cc,
// which share server/service_call.h and use the same registry, statuses, header and guards.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.grpc.pb.h"
#include "base/field_path.h"
#include "config/translate.h"
#include "controllers/controller.h"
#include "server/call_registry.h"
#include "server/connection_quota.h"
#include "server/options.h"
#include "server/request_limits.h"
#include "server/status.h"
#include "server/worker_pool.h"
#include "store/recorder.h"

namespace armbench::server {

/// Sync-API service. A call is validated on its handler thread (sizes before anything is
/// resolved, costs before admission), admitted onto the worker pool (all of a Compare's runs or
/// none; beyond workers + max_queue: RESOURCE_EXHAUSTED at once) before any simulation is
/// built, and streamed by the handler thread alone while the runs fill a bounded queue.
class Service final : public v1::ArmBench::WithRawCallbackMethod_Control<v1::ArmBench::Service> {
 public:
  /// A service of `options`; INVALID_ARGUMENT naming the flag of an option out of its bounds
  /// (ServerOptions::Validate).
  static absl::StatusOr<std::unique_ptr<Service>> Create(const ServerOptions& options);
  ~Service() override;

  grpc::Status ListPresets(grpc::ServerContext* context, const v1::ListPresetsRequest* request,
                           v1::ListPresetsResponse* response) override;
  grpc::Status ListModels(grpc::ServerContext* context, const v1::ListModelsRequest* request,
                          v1::ListModelsResponse* response) override;
  grpc::Status ListControllers(grpc::ServerContext* context,
                               const v1::ListControllersRequest* request,
                               v1::ListControllersResponse* response) override;
  grpc::Status Simulate(grpc::ServerContext* context, const v1::SimulateRequest* request,
                        grpc::ServerWriter<v1::SimulateResponse>* writer) override;
  grpc::Status Compare(grpc::ServerContext* context, const v1::CompareRequest* request,
                       grpc::ServerWriter<v1::CompareResponse>* writer) override;
  /// In server/sweep_call.cc.
  grpc::Status Sweep(grpc::ServerContext* context, const v1::SweepRequest* request,
                     grpc::ServerWriter<v1::SweepResponse>* writer) override;
  /// In server/stability_call.cc.
  grpc::Status Stability(grpc::ServerContext* context, const v1::StabilityRequest* request,
                         v1::StabilityResponse* response) override;
  /// A reactor per call (server/control_call.h), on gRPC's callback API.
  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* Control(
      grpc::CallbackServerContext* context) override;
  /// The results store's calls (server/store_calls.cc), over store/run_queries.h; they need no
  /// worker. FAILED_PRECONDITION when the server has no --store.
  grpc::Status ListRuns(grpc::ServerContext* context, const v1::ListRunsRequest* request,
                        v1::ListRunsResponse* response) override;
  grpc::Status GetRun(grpc::ServerContext* context, const v1::GetRunRequest* request,
                      v1::GetRunResponse* response) override;
  grpc::Status DeleteRuns(grpc::ServerContext* context, const v1::DeleteRunsRequest* request,
                          v1::DeleteRunsResponse* response) override;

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

  const WorkerPool& pool() const { return *pool_; }
  const ConnectionQuota& connections() const { return connections_; }
  const CallRegistry& calls() const { return calls_; }

  /// Test-only: called at the start of every run with its run id, on the thread that runs it
  /// (a pool worker; a Control call's handler; a Stability study's worker, with the study's
  /// label): a throw from it stands for any failure inside a run, e.g. bad_alloc on a chunk.
  /// Set before serving.
  using RunHook = std::function<void(const std::string& run_id)>;
  void SetRunHookForTesting(RunHook hook) { run_hook_ = std::move(hook); }
  /// Test-only: called on a Sweep's handler thread before each of its runs is validated (built
  /// with its pre-run checks, before any run is admitted), with the run's path ("runs[3]"): a
  /// sync point for what happens while a sweep validates. Set before serving.
  void SetValidationHookForTesting(RunHook hook) { validation_hook_ = std::move(hook); }

  /// A run resolved and checked, not built yet.
  struct PlannedRun {
    config::ResolvedRun run;
    std::string label;
    base::FieldPath controller_path;  // the run's Controller: "controller", "runs[2].controller"
    // Replaces the scenario's law when set (a Control client's RemoteController).
    std::unique_ptr<controllers::Controller> controller;
    v1::RunContext context{};  // the request's tags, command line and group
  };
  /// A built run.
  struct Job {
    std::string run_id;
    std::string label;
    std::unique_ptr<sim::Simulation> sim;
    v1::RunHeader header;
    int chunk_samples{config::kDefaultChunkSamples};
    v1::RunContext context;
  };
  template <class Response>
  struct CallState;
  struct SweepRunState;  // server/sweep_call.cc

 private:
  friend class ControlCall;  // server/control_call.cc
  /// The store's recorder of `options` (store, store_samples, store_retention_days); null
  /// without a store; the store's refusal (newer, corrupt, locked) otherwise.
  static absl::StatusOr<std::unique_ptr<store::RunRecorder>> OpenRecorder(
      const ServerOptions& options);
  template <class Response, class Writer>
  grpc::Status SimulateWith(grpc::ServerContext* context, const v1::SimulateRequest& request,
                            Writer* writer);
  template <class Response, class Writer>
  grpc::Status CompareWith(grpc::ServerContext* context, const v1::CompareRequest& request,
                           Writer* writer);
  template <class Writer>
  grpc::Status SweepWith(grpc::ServerContext* context, const v1::SweepRequest& request,
                         Writer* writer);
  /// One run of a sweep into `out`; INTERNAL when its validated scenario fails to build (the
  /// server's failure, not the request's).
  absl::Status RunSweepRun(SweepRunState& run, const Call& call,
                           const std::function<bool()>& cancelled, v1::SweepResponse* out);
  /// Why a run was cancelled, for its summary and the log line ("" for a client's own cancel).
  std::string CancelDetail(const Call& call) const;
  /// The status of a streaming call that ended without a failure inside a run: stalled,
  /// aborted, cancelled by its client, or cut short by shutdown; OK otherwise.
  grpc::Status EndStatus(const Call& call, grpc::ServerContextBase* context) const;
  // Admission, then the simulations are built, then streamed (server/streaming.cc).
  template <class Response, class Writer>
  grpc::Status AdmitAndStream(grpc::ServerContext* context, Writer* writer,
                              std::vector<PlannedRun> planned, bool summary_only);
  /// `run_id` empty: a fresh one (NewRunId). `cancelled` is polled by the simulation's pre-run
  /// check (its cost grows with the run's length): true ends the build with CANCELLED.
  absl::StatusOr<Job> BuildJob(PlannedRun planned, std::string run_id,
                               const std::function<bool()>& cancelled);
  /// Whether a call's building should stop: its client went away or the server is stopping.
  std::function<bool()> Stopping(grpc::ServerContext* context) const;
  /// The status of a call whose build `status` failed: UNAVAILABLE when the server's shutdown
  /// cancelled it, the build's error otherwise.
  grpc::Status BuildFailure(const absl::Status& status) const;
  /// The job of `planned` once its simulation `sim` is built.
  Job JobOf(PlannedRun planned, std::unique_ptr<sim::Simulation> sim, std::string run_id);
  std::string NewRunId();
  /// The one call of a run's end path with the store (server/store_calls.cc): hands the ended
  /// run to the store's writer and waits, parked (its worker and admission slot serve other
  /// runs meanwhile), until it is committed, so a run reported ended is durable. Nothing
  /// without --store, or for a run that was never built (no header).
  void StoreEnded(const v1::RunHeader& header, const std::string& label,
                  const v1::RunContext& context, const v1::RunSummary& summary,
                  std::vector<v1::SampleChunk> chunks);
  bool StoresSamples() const { return recorder_ && recorder_->keeps_samples(); }
  template <class Response, class Writer>
  grpc::Status Stream(grpc::ServerContext* context, Writer* writer, std::vector<Job> jobs,
                      bool summary_only, std::vector<std::uint64_t>& ids,
                      WorkerPool::Admission admission);
  template <class Response>
  void RunJob(std::size_t index, CallState<Response>& state, bool summary_only);
  // Routes Simulate, Compare, Sweep, Stability, Control and ListControllers through
  // request_parsing (field-named errors for bad UTF-8, which the generated handlers answer with
  // INTERNAL and no message, or as a stream that ended).
  void ParseRequestsHere();
  Service(const ServerOptions& options, std::unique_ptr<WorkerPool> pool,
          std::unique_ptr<store::RunRecorder> recorder);

  const ServerOptions options_;
  const RequestLimits limits_;
  std::atomic<bool> draining_{false};
  std::atomic<bool> cancel_all_{false};
  std::atomic<std::uint64_t> next_run_{1};
  RunHook run_hook_;
  RunHook validation_hook_;
  std::unique_ptr<store::RunRecorder> recorder_;  // null without --store; outlives the pool
  std::unique_ptr<WorkerPool> pool_;  // its workers are joined before the registry goes away
  ConnectionQuota connections_;       // what each client connection holds of the pool
  CallRegistry calls_;    // last: its watchdog stops first
};

}  // namespace armbench::server
