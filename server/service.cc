// Service: each RPC registered onto its unit, and the shutdown steps over the shared parts.

#include "server/service.h"

#include <utility>

#include "grpcpp/support/byte_buffer.h"
#include "server/compare_call.h"
#include "server/control_call.h"
#include "server/list_calls.h"
#include "server/run_stream.h"
#include "server/simulate_call.h"
#include "server/stability_call.h"
#include "server/store_calls.h"
#include "server/sweep_call.h"

namespace armbench::server {
absl::StatusOr<std::unique_ptr<Service>> Service::Create(const ServerOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  auto pool = WorkerPool::Create(options.workers, options.max_queue);
  if (!pool.ok()) return pool.status();
  auto recorder = OpenRecorder(options);
  if (!recorder.ok()) return recorder.status();
  return std::unique_ptr<Service>(new Service(options, *std::move(pool), *std::move(recorder)));
}

Service::Service(const ServerOptions& options, std::unique_ptr<WorkerPool> pool,
                 std::unique_ptr<store::RunRecorder> recorder)
    : options_(options),
      limits_(RequestLimits::FromOptions(options)),
      serving_(options.stall_timeout),
      recorder_(std::move(recorder)),
      pool_(std::move(pool)),
      connections_(RunsPerConnection(options)),
      calls_(options.stall_timeout, std::int64_t{options.max_free_heap_mb} << 20),
      runs_(options_, recorder_.get(), *pool_),
      deps_{options_, limits_, *pool_, connections_, calls_, runs_, serving_, run_hook_,
            validation_hook_} {}

Service::~Service() = default;

void Service::BeginDrain() { serving_.BeginDrain(); }

void Service::CancelAll() {
  serving_.CancelAll();
  calls_.WakeAll();  // runs paused on a slow client see it now, not at its next write
}

void Service::AbortAll() {
  serving_.CancelAll();
  calls_.AbortAll();
}

bool Service::WaitIdle(std::chrono::steady_clock::time_point deadline) const {
  if (!calls_.WaitEmpty(deadline)) return false;
  if (!pool_->WaitIdle(deadline)) return false;
  return connections_.WaitEmpty(deadline);
}

int Service::live_calls() const { return calls_.size(); }

grpc::ServerUnaryReactor* Service::ListPresets(grpc::CallbackServerContext* /*context*/,
                                               const v1::ListPresetsRequest*,
                                               v1::ListPresetsResponse* response) {
  return ListPresetsCall(serving_, calls_, response);
}

grpc::ServerUnaryReactor* Service::ListModels(grpc::CallbackServerContext* /*context*/,
                                              const v1::ListModelsRequest*,
                                              v1::ListModelsResponse* response) {
  return ListModelsCall(serving_, calls_, response);
}

grpc::ServerUnaryReactor* Service::ListControllers(grpc::CallbackServerContext* /*context*/,
                                                   const grpc::ByteBuffer* request,
                                                   grpc::ByteBuffer* response) {
  return ListControllersCall(serving_, calls_, *request, response);
}

grpc::ServerWriteReactor<grpc::ByteBuffer>* Service::Simulate(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) {
  return StartSimulateCall(deps_, context, *request);
}

grpc::ServerWriteReactor<grpc::ByteBuffer>* Service::Compare(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) {
  return StartCompareCall(deps_, context, *request);
}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* Service::Control(
    grpc::CallbackServerContext* context) {
  return StartControlCall(deps_, context);
}

grpc::ServerWriteReactor<grpc::ByteBuffer>* Service::Sweep(grpc::CallbackServerContext* context,
                                                           const grpc::ByteBuffer* request) {
  return StartSweepCall(deps_, context, *request);
}

grpc::ServerUnaryReactor* Service::Stability(grpc::CallbackServerContext* context,
                                             const grpc::ByteBuffer* request,
                                             grpc::ByteBuffer* response) {
  return StartStabilityCall(deps_, context, *request, response);
}

grpc::ServerUnaryReactor* Service::ListRuns(grpc::CallbackServerContext* /*context*/,
                                            const v1::ListRunsRequest* request,
                                            v1::ListRunsResponse* response) {
  return ListRunsCall(recorder_.get(), calls_, *request, response);
}

grpc::ServerUnaryReactor* Service::GetRun(grpc::CallbackServerContext* /*context*/,
                                          const v1::GetRunRequest* request,
                                          v1::GetRunResponse* response) {
  return GetRunCall(recorder_.get(), calls_, *request, response);
}

grpc::ServerUnaryReactor* Service::DeleteRuns(grpc::CallbackServerContext* /*context*/,
                                              const v1::DeleteRunsRequest* request,
                                              v1::DeleteRunsResponse* response) {
  return DeleteRunsCall(recorder_.get(), calls_, *request, response);
}

}  // namespace armbench::server
