#pragma once
// Reading a server's results store from the CLI (ListRuns, GetRun): what `history`, `show` and
// `bench --baseline store:…` read.

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "client/connection.h"
#include "store/run_queries.h"

namespace armbench::client {

/// The runs `filter` matches, newest first, at most `limit`, paging through ListRuns.
absl::StatusOr<std::vector<v1::StoredRunEntry>> ListStoredRuns(Connection& connection,
                                                               const v1::RunFilter& filter,
                                                               int limit);

/// The stored run `run_id`.
absl::StatusOr<v1::GetRunResponse> GetStoredRun(Connection& connection, const std::string& run_id);

using store::CommitOf;  // a run's "commit" tag, else the commit of the armbench that ran it

/// "KEY=VALUE" tags into `tags`; INVALID_ARGUMENT naming `flag` for one without '='.
absl::Status ParseTags(const std::vector<std::string>& texts, const std::string& flag,
                       google::protobuf::Map<std::string, std::string>* tags);

}  // namespace armbench::client
