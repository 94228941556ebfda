#include "store/schema.h"

#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"

namespace armbench::store {
namespace {

// Builds a WHERE clause whose values are all parameters.
class Where {
 public:
  explicit Where(Query* query) : query_(query) {}
  // The name of a new parameter holding `value`.
  std::string Param(const std::string& value) {
    query_->params.push_back(value);
    return absl::StrCat("$", query_->params.size());
  }
  void Add(std::string condition) { conditions_.push_back(std::move(condition)); }
  void Equal(const char* column, const std::string& value) {
    if (!value.empty()) Add(absl::StrCat(column, " = ", Param(value)));
  }
  std::string Clause() const {
    return conditions_.empty() ? "" : absl::StrCat(" WHERE ", absl::StrJoin(conditions_, " AND "));
  }

 private:
  Query* query_;
  std::vector<std::string> conditions_;
};

std::string TagCondition(Where& where, const std::string& key, const std::string& value) {
  return absl::StrCat(
      "EXISTS (SELECT 1 FROM run_tags t WHERE t.run_id = runs.id AND t.key = ", where.Param(key),
      " AND t.value = ", where.Param(value), ")");
}

void AddFilter(const v1::RunFilter& filter, Where& where) {
  where.Equal("preset", filter.preset());
  where.Equal("controller", filter.controller());
  where.Equal("label", filter.label());
  where.Equal("run_group", filter.group());
  // Sorted by key: the same filter gives the same statement (and the same query plan).
  std::map<std::string, std::string> tags(filter.tags().begin(), filter.tags().end());
  for (const auto& [key, value] : tags) where.Add(TagCondition(where, key, value));
  if (!filter.commit().empty()) {
    const std::string commit = where.Param(filter.commit());
    where.Add(absl::StrCat("(git_commit = ", commit,
                           " OR EXISTS (SELECT 1 FROM run_tags t WHERE t.run_id = runs.id AND "
                           "t.key = 'commit' AND t.value = ",
                           commit, "))"));
  }
  // Times are compared as IsoTimeUtc text, which orders as time does (run_queries.cc
  // normalizes the filter's).
  if (!filter.since().empty()) where.Add(absl::StrCat("start_time >= ", where.Param(filter.since())));
  if (!filter.until().empty()) where.Add(absl::StrCat("start_time < ", where.Param(filter.until())));
}

}  // namespace

std::vector<Migration> Migrations(const std::string& blob) {
  std::vector<Migration> migrations = {
      {1,
       {
           "CREATE TABLE armbench_schema (version INTEGER NOT NULL)",
           // One row per run; the columns a filter reads, and the messages as stored (entry:
           // what ListRuns lists; header, summary; chunks: the samples, zlib-compressed).
           "CREATE TABLE runs ("
           " id TEXT PRIMARY KEY,"
           " server_run_id TEXT NOT NULL,"
           " start_time TEXT NOT NULL,"
           " end_time TEXT NOT NULL,"
           " preset TEXT NOT NULL,"
           " controller TEXT NOT NULL,"
           " label TEXT NOT NULL,"
           " reason INTEGER NOT NULL,"
           " git_commit TEXT NOT NULL,"
           " run_group TEXT NOT NULL,"
           " entry {blob} NOT NULL,"
           " header {blob} NOT NULL,"
           " summary {blob} NOT NULL,"
           " chunks {blob})",
           "CREATE INDEX runs_by_time ON runs (start_time, id)",
           "CREATE INDEX runs_by_preset ON runs (preset, start_time)",
           "CREATE INDEX runs_by_controller ON runs (controller, start_time)",
           "CREATE INDEX runs_by_label ON runs (label, start_time)",
           "CREATE INDEX runs_by_commit ON runs (git_commit)",
           "CREATE INDEX runs_by_group ON runs (run_group)",
           "CREATE TABLE run_tags ("
           " run_id TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,"
           " key TEXT NOT NULL,"
           " value TEXT NOT NULL,"
           " PRIMARY KEY (run_id, key))",
           "CREATE INDEX run_tags_by_value ON run_tags (key, value, run_id)",
           // Every metric of a run, so a query can select or order by one.
           "CREATE TABLE run_metrics ("
           " run_id TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,"
           " name TEXT NOT NULL,"
           " value DOUBLE PRECISION NOT NULL,"
           " PRIMARY KEY (run_id, name))",
           "CREATE INDEX run_metrics_by_name ON run_metrics (name, value)",
           "INSERT INTO armbench_schema (version) VALUES (0)",
       }},
  };
  for (Migration& migration : migrations) {
    for (std::string& statement : migration.statements) {
      statement = absl::StrReplaceAll(statement, {{"{blob}", blob}});
    }
  }
  return migrations;
}

Query ListQuery(const v1::RunFilter& filter, const PageStart& start, int limit) {
  Query query;
  Where where(&query);
  AddFilter(filter, where);
  if (!start.start_time.empty()) {
    const std::string time = where.Param(start.start_time);
    const std::string id = where.Param(start.run_id);
    where.Add(absl::StrCat("(start_time < ", time, " OR (start_time = ", time, " AND id < ", id,
                           "))"));
  }
  query.sql = absl::StrCat("SELECT entry FROM runs", where.Clause(),
                           " ORDER BY start_time DESC, id DESC LIMIT ", limit);
  return query;
}

Query DeleteQuery(const v1::RunFilter& filter) {
  Query query;
  Where where(&query);
  AddFilter(filter, where);
  query.sql = absl::StrCat("DELETE FROM runs", where.Clause());
  return query;
}

}  // namespace armbench::store
