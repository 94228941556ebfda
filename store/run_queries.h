#pragma once
// The store's RPCs as plain functions, request -> response, checked as the API documents them
// (INVALID_ARGUMENT naming the field and the bound): what the server's ListRuns, GetRun and
// DeleteRuns answer, and what any other reader of a store (a dashboard) calls.

#include <string>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "base/field_path.h"
#include "store/store.h"

namespace armbench::store {

inline constexpr int kDefaultPageSize = 100;
inline constexpr int kMaxPageSize = 1000;
// Bounds of a request's RunContext (and of a filter's values).
inline constexpr int kMaxTags = 32;
inline constexpr std::size_t kMaxTagKeyBytes = 64;
inline constexpr std::size_t kMaxTagValueBytes = 256;
inline constexpr std::size_t kMaxCommandLineBytes = 4096;
inline constexpr std::size_t kMaxGroupBytes = 256;

/// OK when the context is within its bounds; INVALID_ARGUMENT naming `path`'s field otherwise.
absl::Status CheckRunContext(const v1::RunContext& context, const base::FieldPath& path);

/// A stored run's commit, as a filter's `commit` reads it (schema.cc): its "commit" tag, else the
/// commit of the armbench that ran it.
std::string CommitOf(const v1::StoredRunEntry& entry);

absl::StatusOr<v1::ListRunsResponse> ListRuns(Store& store, const v1::ListRunsRequest& request);
absl::StatusOr<v1::GetRunResponse> GetRun(Store& store, const v1::GetRunRequest& request);
/// Refuses an empty filter (it would delete every run).
absl::StatusOr<v1::DeleteRunsResponse> DeleteRuns(Store& store,
                                                  const v1::DeleteRunsRequest& request);

}  // namespace armbench::store
