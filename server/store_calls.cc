#include "server/store_calls.h"

#include "server/list_calls.h"
#include "server/status.h"
#include "store/run_queries.h"

namespace armbench::server {
namespace {

grpc::Status NoStore() {
  return Error(grpc::StatusCode::FAILED_PRECONDITION,
               "this server keeps no results store (start armbench-server with --store PATH)");
}

// One store query answered into `response`.
template <class Response, class Query>
grpc::ServerUnaryReactor* Answer(store::RunRecorder* recorder, CallRegistry& calls,
                                 Response* response,
                                 const Query& query) {
  if (recorder == nullptr) return Answered(calls, NoStore());
  auto answer = query(recorder->store());
  if (!answer.ok()) return Answered(calls, ToGrpc(answer.status()));
  *response = *std::move(answer);
  return Answered(calls, grpc::Status::OK);
}

}  // namespace

absl::StatusOr<std::unique_ptr<store::RunRecorder>> OpenRecorder(const ServerOptions& options) {
  if (options.store.empty()) return nullptr;
  auto opened = store::Store::Open(options.store);
  if (!opened.ok()) return opened.status();
  return store::RunRecorder::Create(
      *std::move(opened),
      {.samples = options.store_samples, .retention_days = options.store_retention_days});
}

grpc::ServerUnaryReactor* ListRunsCall(store::RunRecorder* recorder,
                                       CallRegistry& calls,
                                       const v1::ListRunsRequest& request,
                                       v1::ListRunsResponse* response) {
  return Answer(recorder, calls, response,
                [&](auto& store) { return store::ListRuns(store, request); });
}

grpc::ServerUnaryReactor* GetRunCall(store::RunRecorder* recorder,
                                     CallRegistry& calls,
                                     const v1::GetRunRequest& request,
                                     v1::GetRunResponse* response) {
  return Answer(recorder, calls, response,
                [&](auto& store) { return store::GetRun(store, request); });
}

grpc::ServerUnaryReactor* DeleteRunsCall(store::RunRecorder* recorder,
                                         CallRegistry& calls,
                                         const v1::DeleteRunsRequest& request,
                                         v1::DeleteRunsResponse* response) {
  return Answer(recorder, calls, response,
                [&](auto& store) { return store::DeleteRuns(store, request); });
}

}  // namespace armbench::server
