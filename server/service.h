#pragma once
// The armbench.v1.ArmBench service: a thin registration of each RPC's unit on gRPC's callback
// API, over the dependencies they share.
//
// One unit per RPC, each given its dependencies explicitly (server/call_deps.h: the worker
// pool, the request limits, the call registry, the connection quota, the run builder, the
// serving state): server/simulate_call.*, server/compare_call.* (both streamed by
// server/run_stream.*), server/sweep_call.*, server/stability_call.*, server/list_calls.*,
// server/store_calls.*, server/control_call.*.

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
#include "server/call_deps.h"
#include "server/call_registry.h"
#include "server/connection_quota.h"
#include "server/options.h"
#include "server/request_limits.h"
#include "server/run_builder.h"
#include "server/status.h"
#include "server/worker_pool.h"
#include "store/recorder.h"

namespace armbench::server {

using v1grpc = v1::ArmBench;  // the generated service's class

/// The generated service with every method on the callback API; the raw ones (grpc::ByteBuffer
/// requests) parse their request from its bytes with field-named errors
/// (config/request_parsing.h), which the generated handlers answer with INTERNAL and no message.
using CallbackBase =
    v1grpc::WithCallbackMethod_ListPresets<
    v1grpc::WithRawCallbackMethod_ListControllers<
    v1grpc::WithRawCallbackMethod_Simulate<
    v1grpc::WithRawCallbackMethod_Compare<
    v1grpc::WithCallbackMethod_ListModels<
    v1grpc::WithRawCallbackMethod_Sweep<
    v1grpc::WithRawCallbackMethod_Stability<
    v1grpc::WithCallbackMethod_ListRuns<
    v1grpc::WithCallbackMethod_GetRun<
    v1grpc::WithCallbackMethod_DeleteRuns<
    v1grpc::WithRawCallbackMethod_Control<
    v1grpc::Service>>>>>>>>>>>;

/// A call is validated where it arrives (sizes before anything is resolved, costs before
/// admission), admitted onto the worker pool (all of a Compare's runs or none; beyond workers +
/// max_queue: RESOURCE_EXHAUSTED at once) before any simulation is built, run on the pool's
/// workers, and streamed by its reactor, one write at a time.
class Service final : public CallbackBase {
 public:
  /// A service of `options`; INVALID_ARGUMENT naming the flag of an option out of its bounds
  /// (ServerOptions::Validate).
  static absl::StatusOr<std::unique_ptr<Service>> Create(const ServerOptions& options);
  ~Service() override;

  grpc::ServerUnaryReactor* ListPresets(grpc::CallbackServerContext* context,
                                        const v1::ListPresetsRequest* request,
                                        v1::ListPresetsResponse* response) override;
  grpc::ServerUnaryReactor* ListModels(grpc::CallbackServerContext* context,
                                       const v1::ListModelsRequest* request,
                                       v1::ListModelsResponse* response) override;
  grpc::ServerUnaryReactor* ListControllers(grpc::CallbackServerContext* context,
                                            const grpc::ByteBuffer* request,
                                            grpc::ByteBuffer* response) override;
  grpc::ServerWriteReactor<grpc::ByteBuffer>* Simulate(grpc::CallbackServerContext* context,
                                                       const grpc::ByteBuffer* request) override;
  grpc::ServerWriteReactor<grpc::ByteBuffer>* Compare(grpc::CallbackServerContext* context,
                                                      const grpc::ByteBuffer* request) override;
  grpc::ServerWriteReactor<grpc::ByteBuffer>* Sweep(grpc::CallbackServerContext* context,
                                                    const grpc::ByteBuffer* request) override;
  grpc::ServerUnaryReactor* Stability(grpc::CallbackServerContext* context,
                                      const grpc::ByteBuffer* request,
                                      grpc::ByteBuffer* response) override;
  /// The results store's calls (server/store_calls.*). FAILED_PRECONDITION when the server has
  /// no --store.
  grpc::ServerUnaryReactor* ListRuns(grpc::CallbackServerContext* context,
                                     const v1::ListRunsRequest* request,
                                     v1::ListRunsResponse* response) override;
  grpc::ServerUnaryReactor* GetRun(grpc::CallbackServerContext* context,
                                   const v1::GetRunRequest* request,
                                   v1::GetRunResponse* response) override;
  grpc::ServerUnaryReactor* DeleteRuns(grpc::CallbackServerContext* context,
                                       const v1::DeleteRunsRequest* request,
                                       v1::DeleteRunsResponse* response) override;

  /// A reactor per call (server/control_call.h).
  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* Control(
      grpc::CallbackServerContext* context) override;

  /// New calls are refused with UNAVAILABLE from now on.
  void BeginDrain();
  /// Every admitted run stops within one chunk; a stream whose client reads still gets its
  /// samples, its summaries and ends with UNAVAILABLE.
  void CancelAll();
  /// Every live call is cancelled outright (ServerContext::TryCancel) and its queue closed, so
  /// its runs and its reactor end even when the client has stopped reading. Calls that start
  /// later are aborted as they register.
  void AbortAll();
  /// Waits until no call is live and no run admitted, or `deadline`; true when idle.
  bool WaitIdle(std::chrono::steady_clock::time_point deadline) const;
  /// Streaming calls in progress.
  int live_calls() const;

  const WorkerPool& pool() const { return *pool_; }
  const ConnectionQuota& connections() const { return connections_; }
  const CallRegistry& calls() const { return calls_; }

  using RunHook = server::RunHook;
  /// Test-only: called at the start of every run with its run id, on the thread that runs it
  /// (a pool worker; a Control call's handler; a Stability study's worker, with the study's
  /// label): a throw from it stands for any failure inside a run, e.g. bad_alloc on a chunk.
  /// Set before serving.
  void SetRunHookForTesting(RunHook hook) { run_hook_ = std::move(hook); }
  /// Test-only: called before each of a Sweep's runs is validated (built with its pre-run
  /// checks, before any run is admitted), with the run's path ("runs[3]"), on the thread the
  /// call arrived on: a sync point for what happens while a sweep validates. Set before serving.
  void SetValidationHookForTesting(RunHook hook) { validation_hook_ = std::move(hook); }

  using PlannedRun = server::PlannedRun;
  using Job = server::Job;

 private:
  Service(const ServerOptions& options, std::unique_ptr<WorkerPool> pool,
          std::unique_ptr<store::RunRecorder> recorder);

  const ServerOptions options_;
  const RequestLimits limits_;
  ServingState serving_;
  RunHook run_hook_;
  RunHook validation_hook_;
  std::unique_ptr<store::RunRecorder> recorder_;  // null without --store; outlives the pool
  std::unique_ptr<WorkerPool> pool_;  // its workers are joined before the registry goes away
  ConnectionQuota connections_;       // what each client connection holds of the pool
  CallRegistry calls_;    // its watchdog stops before the pool's workers are joined
  RunBuilder runs_;
  const CallDeps deps_;   // what every call's unit is given
};

}  // namespace armbench::server
