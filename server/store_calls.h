#pragma once
// The results store's RPCs (ListRuns, GetRun, DeleteRuns): plain functions of
// store/run_queries.h behind a thin reactor each; they need no worker.

#include <memory>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "grpcpp/support/server_callback.h"
#include "server/call_registry.h"
#include "server/options.h"
#include "store/recorder.h"

namespace armbench::server {

/// The store's recorder of `options` (store, store_samples, store_retention_days); null
/// without a store; the store's refusal (newer, corrupt, locked) otherwise.
absl::StatusOr<std::unique_ptr<store::RunRecorder>> OpenRecorder(const ServerOptions& options);

/// FAILED_PRECONDITION when `recorder` is null (the server has no --store). `calls`: where
/// the call's end is counted.
grpc::ServerUnaryReactor* ListRunsCall(store::RunRecorder* recorder,
                                       CallRegistry& calls,
                                       const v1::ListRunsRequest& request,
                                       v1::ListRunsResponse* response);
grpc::ServerUnaryReactor* GetRunCall(store::RunRecorder* recorder,
                                     CallRegistry& calls,
                                     const v1::GetRunRequest& request,
                                     v1::GetRunResponse* response);
grpc::ServerUnaryReactor* DeleteRunsCall(store::RunRecorder* recorder,
                                         CallRegistry& calls,
                                         const v1::DeleteRunsRequest& request,
                                         v1::DeleteRunsResponse* response);

}  // namespace armbench::server
