#include "store/run_queries.h"

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "base/check.h"
#include "store/provenance.h"

namespace armbench::store {
namespace {

using base::Check;
using base::FieldPath;

bool IsKeyChar(char c) { return absl::ascii_isalnum(c) || c == '_' || c == '.' || c == '-'; }

absl::Status CheckTags(const google::protobuf::Map<std::string, std::string>& tags,
                       const FieldPath& path) {
  if (auto s = Check::MaxCount(path, tags.size(), kMaxTags); !s.ok()) return s;
  for (const auto& [key, value] : tags) {
    if (key.empty()) return Check::Invalid(path, "a tag's key must not be empty");
    if (auto s = Check::MaxBytes(path.Field("key"), key.size(), kMaxTagKeyBytes); !s.ok()) {
      return s;
    }
    for (char c : key) {
      if (!IsKeyChar(c)) {
        return Check::Invalid(path, absl::StrCat("a tag's key must be made of [A-Za-z0-9_.-], "
                                                 "got '", key, "'"));
      }
    }
    if (auto s = Check::MaxBytes(path.Field(key), value.size(), kMaxTagValueBytes); !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

// The filter with its times in IsoTimeUtc's form (the stored form, which orders as text), or
// INVALID_ARGUMENT naming the field.
absl::StatusOr<v1::RunFilter> CheckedFilter(const v1::RunFilter& filter, const FieldPath& path) {
  v1::RunFilter out = filter;
  if (auto s = CheckTags(filter.tags(), path.Field("tags")); !s.ok()) return s;
  const std::pair<const char*, const std::string*> texts[] = {
      {"preset", &filter.preset()}, {"controller", &filter.controller()},
      {"label", &filter.label()},   {"commit", &filter.commit()},
      {"group", &filter.group()}};
  for (const auto& [name, text] : texts) {
    if (auto s = Check::MaxBytes(path.Field(name), text->size(), kMaxGroupBytes); !s.ok()) {
      return s;
    }
  }
  if (!filter.since().empty()) {
    auto since = ParseIsoTime(filter.since(), path.Field("since").str());
    if (!since.ok()) return since.status();
    out.set_since(IsoTimeUtc(*since));
  }
  if (!filter.until().empty()) {
    auto until = ParseIsoTime(filter.until(), path.Field("until").str());
    if (!until.ok()) return until.status();
    out.set_until(IsoTimeUtc(*until));
  }
  return out;
}

bool IsEmpty(const v1::RunFilter& f) {
  return f.preset().empty() && f.controller().empty() && f.label().empty() && f.tags().empty() &&
         f.commit().empty() && f.since().empty() && f.until().empty() && f.group().empty();
}

// A page token: the last run's start time and id, "TIME/ID".
std::string PageToken(const v1::StoredRunEntry& last) {
  return absl::StrCat(last.start_time(), "/", last.run_id());
}

absl::StatusOr<PageStart> ParsePageToken(const std::string& token) {
  if (token.empty()) return PageStart{};
  const std::vector<std::string> parts = absl::StrSplit(token, absl::MaxSplits('/', 1));
  if (parts.size() != 2 || !ParseIsoTime(parts[0], "page_token").ok()) {
    return Check::Invalid(FieldPath().Field("page_token"),
                          "must be a next_page_token of an earlier ListRuns, got '" + token + "'");
  }
  return PageStart{parts[0], parts[1]};
}

}  // namespace

std::string CommitOf(const v1::StoredRunEntry& entry) {
  const auto tag = entry.tags().find("commit");
  return tag != entry.tags().end() ? tag->second : entry.provenance().git_commit();
}

absl::Status CheckRunContext(const v1::RunContext& context, const FieldPath& path) {
  if (auto s = CheckTags(context.tags(), path.Field("tags")); !s.ok()) return s;
  if (auto s = Check::MaxBytes(path.Field("command_line"), context.command_line().size(),
                               kMaxCommandLineBytes);
      !s.ok()) {
    return s;
  }
  return Check::MaxBytes(path.Field("group"), context.group().size(), kMaxGroupBytes);
}

absl::StatusOr<v1::ListRunsResponse> ListRuns(Store& store, const v1::ListRunsRequest& request) {
  const FieldPath size_path = FieldPath().Field("page_size");
  if (auto s = Check::AtLeast(size_path, request.page_size(), 0); !s.ok()) return s;
  if (auto s = Check::AtMost(size_path, request.page_size(), kMaxPageSize); !s.ok()) return s;
  auto filter = CheckedFilter(request.filter(), FieldPath().Field("filter"));
  if (!filter.ok()) return filter.status();
  auto start = ParsePageToken(request.page_token());
  if (!start.ok()) return start.status();
  const int size = request.page_size() == 0 ? kDefaultPageSize : request.page_size();
  // One more than the page: whether there is a next page, without a count.
  auto entries = store.List(*filter, *start, size + 1);
  if (!entries.ok()) return entries.status();
  v1::ListRunsResponse response;
  const bool more = static_cast<int>(entries->size()) > size;
  if (more) entries->pop_back();
  for (v1::StoredRunEntry& entry : *entries) *response.add_runs() = std::move(entry);
  if (more) response.set_next_page_token(PageToken(response.runs(size - 1)));
  return response;
}

absl::StatusOr<v1::GetRunResponse> GetRun(Store& store, const v1::GetRunRequest& request) {
  const FieldPath path = FieldPath().Field("run_id");
  if (request.run_id().empty()) return Check::Invalid(path, "must name a stored run");
  if (auto s = Check::MaxBytes(path, request.run_id().size(), kMaxGroupBytes); !s.ok()) return s;
  return store.Get(request.run_id());
}

absl::StatusOr<v1::DeleteRunsResponse> DeleteRuns(Store& store,
                                                  const v1::DeleteRunsRequest& request) {
  const FieldPath path = FieldPath().Field("filter");
  if (IsEmpty(request.filter())) {
    return Check::Invalid(path, "must set at least one field (an empty filter would delete "
                                "every run)");
  }
  auto filter = CheckedFilter(request.filter(), path);
  if (!filter.ok()) return filter.status();
  auto deleted = store.Delete(*filter);
  if (!deleted.ok()) return deleted.status();
  v1::DeleteRunsResponse response;
  response.set_deleted(*deleted);
  return response;
}

}  // namespace armbench::store
