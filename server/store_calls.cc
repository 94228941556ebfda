// Service and the results store: the store's calls (ListRuns, GetRun, DeleteRuns, plain
// functions of store/run_queries.h behind a thin handler each) and the one place a run's end
// hands the run to the store (StoreEnded).

#include "absl/strings/str_cat.h"
#include "server/service.h"
#include "server/service_call.h"
#include "store/provenance.h"
#include "store/run_queries.h"

namespace armbench::server {
namespace {

grpc::Status NoStore() {
  return Error(grpc::StatusCode::FAILED_PRECONDITION,
               "this server keeps no results store (start armbench-server with --store PATH)");
}

// The registry name of the scenario's controller: the name of its oneof's field.
std::string ControllerName(const v1::Controller& controller) {
  const auto* oneof = controller.GetDescriptor()->FindOneofByName("params");
  const auto* field = controller.GetReflection()->GetOneofFieldDescriptor(controller, oneof);
  return field == nullptr ? "" : field->name();
}

}  // namespace

absl::StatusOr<std::unique_ptr<store::RunRecorder>> Service::OpenRecorder(
    const ServerOptions& options) {
  if (options.store.empty()) return nullptr;
  auto opened = store::Store::Open(options.store);
  if (!opened.ok()) return opened.status();
  return store::RunRecorder::Create(
      *std::move(opened),
      {.samples = options.store_samples, .retention_days = options.store_retention_days});
}

void Service::StoreEnded(const v1::RunHeader& header, const std::string& label,
                         const v1::RunContext& context, const v1::RunSummary& summary,
                         std::vector<v1::SampleChunk> chunks) {
  if (!recorder_ || header.stored_run_id().empty()) return;
  v1::GetRunResponse run;
  v1::StoredRunEntry& entry = *run.mutable_entry();
  entry.set_run_id(header.stored_run_id());
  entry.set_server_run_id(header.run_id());
  entry.set_start_time(header.provenance().start_time());
  entry.set_end_time(store::IsoTimeUtc(absl::Now()));
  entry.set_preset(header.scenario().preset());
  entry.set_controller(ControllerName(header.scenario().controller()));
  entry.set_label(label.empty() ? entry.controller() : label);
  entry.set_reason(summary.reason());
  *entry.mutable_tags() = context.tags();
  entry.set_group(context.group());
  *entry.mutable_metrics() = summary.metrics();
  *entry.mutable_provenance() = header.provenance();
  *run.mutable_header() = header;
  *run.mutable_summary() = summary;
  for (v1::SampleChunk& chunk : chunks) *run.add_chunks() = std::move(chunk);
  const std::shared_future<absl::Status> stored = recorder_->Record(std::move(run));
  if (stored.wait_for(std::chrono::seconds(0)) == std::future_status::ready) return;
  const bool parked = pool_->Park();
  stored.wait();
  if (parked) pool_->Unpark();
}

grpc::Status Service::ListRuns(grpc::ServerContext*, const v1::ListRunsRequest* request,
                               v1::ListRunsResponse* response) {
  if (!recorder_) return NoStore();
  auto answer = store::ListRuns(recorder_->store(), *request);
  if (!answer.ok()) return ToGrpc(answer.status());
  *response = *std::move(answer);
  return grpc::Status::OK;
}

grpc::Status Service::GetRun(grpc::ServerContext*, const v1::GetRunRequest* request,
                             v1::GetRunResponse* response) {
  if (!recorder_) return NoStore();
  auto answer = store::GetRun(recorder_->store(), *request);
  if (!answer.ok()) return ToGrpc(answer.status());
  *response = *std::move(answer);
  return grpc::Status::OK;
}

grpc::Status Service::DeleteRuns(grpc::ServerContext*, const v1::DeleteRunsRequest* request,
                                 v1::DeleteRunsResponse* response) {
  if (!recorder_) return NoStore();
  auto answer = store::DeleteRuns(recorder_->store(), *request);
  if (!answer.ok()) return ToGrpc(answer.status());
  *response = *std::move(answer);
  return grpc::Status::OK;
}

}  // namespace armbench::server
