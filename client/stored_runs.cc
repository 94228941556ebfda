#include "client/stored_runs.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace armbench::client {

absl::StatusOr<std::vector<v1::StoredRunEntry>> ListStoredRuns(Connection& connection,
                                                               const v1::RunFilter& filter,
                                                               int limit) {
  std::vector<v1::StoredRunEntry> entries;
  v1::ListRunsRequest request;
  *request.mutable_filter() = filter;
  do {
    request.set_page_size(std::min(1000, limit - static_cast<int>(entries.size())));
    grpc::ClientContext context;
    v1::ListRunsResponse page;
    const grpc::Status status = connection.stub().ListRuns(&context, request, &page);
    if (!status.ok()) return RpcError(status, connection.target());
    for (v1::StoredRunEntry& entry : *page.mutable_runs()) entries.push_back(std::move(entry));
    request.set_page_token(page.next_page_token());
  } while (!request.page_token().empty() && static_cast<int>(entries.size()) < limit);
  return entries;
}

absl::StatusOr<v1::GetRunResponse> GetStoredRun(Connection& connection, const std::string& run_id) {
  grpc::ClientContext context;
  v1::GetRunRequest request;
  request.set_run_id(run_id);
  v1::GetRunResponse run;
  const grpc::Status status = connection.stub().GetRun(&context, request, &run);
  if (!status.ok()) return RpcError(status, connection.target());
  return run;
}

absl::Status ParseTags(const std::vector<std::string>& texts, const std::string& flag,
                       google::protobuf::Map<std::string, std::string>* tags) {
  for (const std::string& text : texts) {
    const auto equals = text.find('=');
    if (equals == std::string::npos || equals == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(flag, ": must be KEY=VALUE, got '", text, "'"));
    }
    (*tags)[text.substr(0, equals)] = text.substr(equals + 1);
  }
  return absl::OkStatus();
}

}  // namespace armbench::client
