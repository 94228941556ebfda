#include "store/postgres_store.h"

#include <mutex>
#include <pqxx/pqxx>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "store/provenance.h"
#include "store/row_codec.h"
#include "store/schema.h"

namespace armbench::store {
namespace {

// The key of the advisory lock that serializes migrations ("armbench" in ASCII).
constexpr long long kMigrationLock = 0x61726d62656e6368;

absl::Status Refused(const std::string& uri, const std::string& why) {
  return absl::FailedPreconditionError(absl::StrCat("store ", uri, ": ", why));
}

// The URI without its password, for messages.
std::string Shown(const std::string& uri) {
  const auto at = uri.find('@');
  const auto scheme = uri.find("://");
  if (at == std::string::npos || scheme == std::string::npos) return uri;
  const auto colon = uri.find(':', scheme + 3);
  if (colon == std::string::npos || colon > at) return uri;
  return absl::StrCat(uri.substr(0, colon), ":***", uri.substr(at));
}

class PostgresStore final : public Store {
 public:
  PostgresStore(std::string uri, std::unique_ptr<pqxx::connection> writer,
                std::unique_ptr<pqxx::connection> reader, int version)
      : uri_(std::move(uri)), writer_(std::move(writer)), reader_(std::move(reader)),
        version_(version) {}

  absl::Status Put(std::span<const v1::GetRunResponse> runs) override {
    std::lock_guard lock(write_mu_);
    try {
      pqxx::work work(*writer_);
      for (const v1::GetRunResponse& run : runs) {
        const v1::StoredRunEntry& e = run.entry();
        const std::string chunks = CompressChunks(run);
        const auto insert = [&](const auto& chunks_param) {
          work.exec_params(
              "INSERT INTO runs (id, server_run_id, start_time, end_time, preset, controller, "
              "label, reason, git_commit, run_group, entry, header, summary, chunks) "
              "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14)",
              e.run_id(), e.server_run_id(), e.start_time(), e.end_time(), e.preset(),
              e.controller(), e.label(), static_cast<int>(e.reason()),
              e.provenance().git_commit(), e.group(), pqxx::binarystring(e.SerializeAsString()),
              pqxx::binarystring(run.header().SerializeAsString()),
              pqxx::binarystring(run.summary().SerializeAsString()), chunks_param);
        };
        if (chunks.empty()) {
          insert(nullptr);
        } else {
          insert(pqxx::binarystring(chunks));
        }
        for (const auto& [key, value] : e.tags()) {
          work.exec_params("INSERT INTO run_tags (run_id, key, value) VALUES ($1, $2, $3)",
                           e.run_id(), key, value);
        }
        for (const auto& [name, value] : e.metrics()) {
          work.exec_params("INSERT INTO run_metrics (run_id, name, value) VALUES ($1, $2, $3)",
                           e.run_id(), name, absl::StrFormat("%.17g", value));
        }
      }
      work.commit();
      return absl::OkStatus();
    } catch (const std::exception& error) {
      return Failed("storing runs", error);
    }
  }

  absl::StatusOr<std::vector<v1::StoredRunEntry>> List(const v1::RunFilter& filter,
                                                       const PageStart& start,
                                                       int limit) override {
    std::lock_guard lock(read_mu_);
    try {
      pqxx::read_transaction read(*reader_);
      const Query query = ListQuery(filter, start, limit);
      const pqxx::result rows =
          read.exec_params(query.sql, pqxx::prepare::make_dynamic_params(query.params));
      std::vector<v1::StoredRunEntry> entries;
      for (const pqxx::row& row : rows) {
        v1::StoredRunEntry& entry = entries.emplace_back();
        if (auto s = ParseColumn(pqxx::binarystring(row[0]).str(), "?", "entry", &entry);
            !s.ok()) {
          return s;
        }
      }
      return entries;
    } catch (const std::exception& error) {
      return Failed("listing runs", error);
    }
  }

  absl::StatusOr<v1::GetRunResponse> Get(const std::string& run_id) override {
    std::lock_guard lock(read_mu_);
    try {
      pqxx::read_transaction read(*reader_);
      const pqxx::result rows = read.exec_params(
          "SELECT entry, header, summary, chunks FROM runs WHERE id = $1", run_id);
      if (rows.empty()) {
        return absl::NotFoundError(absl::StrCat("run_id: no stored run '", run_id, "'"));
      }
      const pqxx::row& row = rows[0];
      v1::GetRunResponse run;
      if (auto s = ParseColumn(pqxx::binarystring(row[0]).str(), run_id, "entry",
                               run.mutable_entry());
          !s.ok()) {
        return s;
      }
      if (auto s = ParseColumn(pqxx::binarystring(row[1]).str(), run_id, "header",
                               run.mutable_header());
          !s.ok()) {
        return s;
      }
      if (auto s = ParseColumn(pqxx::binarystring(row[2]).str(), run_id, "summary",
                               run.mutable_summary());
          !s.ok()) {
        return s;
      }
      if (!row[3].is_null()) {
        if (auto s = DecompressChunks(pqxx::binarystring(row[3]).str(), &run); !s.ok()) return s;
      }
      return run;
    } catch (const std::exception& error) {
      return Failed("reading a run", error);
    }
  }

  absl::StatusOr<std::int64_t> Delete(const v1::RunFilter& filter) override {
    return Execute(DeleteQuery(filter));
  }
  absl::StatusOr<std::int64_t> DeleteStartedBefore(absl::Time time) override {
    return Execute(Query{"DELETE FROM runs WHERE start_time < $1", {IsoTimeUtc(time)}});
  }
  int schema_version() const override { return version_; }

 private:
  absl::Status Failed(const std::string& what, const std::exception& error) const {
    return absl::InternalError(absl::StrCat("store ", Shown(uri_), ": ", what, ": ", error.what()));
  }
  absl::StatusOr<std::int64_t> Execute(const Query& query) {
    std::lock_guard lock(write_mu_);
    try {
      pqxx::work work(*writer_);
      const pqxx::result result =
          work.exec_params(query.sql, pqxx::prepare::make_dynamic_params(query.params));
      work.commit();
      return static_cast<std::int64_t>(result.affected_rows());
    } catch (const std::exception& error) {
      return Failed("deleting runs", error);
    }
  }

  const std::string uri_;
  std::mutex write_mu_;
  std::unique_ptr<pqxx::connection> writer_;  // guarded by write_mu_
  std::mutex read_mu_;
  std::unique_ptr<pqxx::connection> reader_;  // guarded by read_mu_
  const int version_;
};

// The schema brought to this armbench's version, under the migration lock; the version.
absl::StatusOr<int> Migrate(const std::string& uri, pqxx::connection& connection,
                            const OpenOptions& options) {
  pqxx::work work(connection);
  work.exec(absl::StrCat("SET LOCAL lock_timeout = ",
                         absl::ToInt64Milliseconds(options.lock_timeout)));
  try {
    work.exec_params("SELECT pg_advisory_xact_lock($1)", kMigrationLock);
  } catch (const pqxx::sql_error& error) {
    return Refused(Shown(uri), absl::StrCat("locked by another process (waited ",
                                            absl::FormatDuration(options.lock_timeout),
                                            "): ", error.what()));
  }
  const bool versioned = !work.exec("SELECT to_regclass('armbench_schema')")[0][0].is_null();
  int version = 0;
  if (versioned) {
    const pqxx::result rows = work.exec("SELECT version FROM armbench_schema");
    if (rows.empty()) return Refused(Shown(uri), "corrupt: its armbench_schema table holds no version");
    version = rows[0][0].as<int>();
  } else if (!work.exec("SELECT to_regclass('runs')")[0][0].is_null()) {
    return Refused(Shown(uri),
                   "not an armbench store (a database with a runs table but no armbench_schema)");
  }
  if (version > CurrentSchemaVersion()) {
    return Refused(Shown(uri), absl::StrCat("schema version ", version,
                                            " is newer than this armbench's (",
                                            CurrentSchemaVersion(), "): use a newer armbench"));
  }
  for (const Migration& migration : Migrations("BYTEA")) {
    if (migration.version <= version) continue;
    for (const std::string& statement : migration.statements) work.exec(statement);
    work.exec(absl::StrCat("UPDATE armbench_schema SET version = ", migration.version));
  }
  work.commit();
  return CurrentSchemaVersion();
}

}  // namespace

absl::StatusOr<std::unique_ptr<Store>> OpenPostgresStore(const std::string& uri,
                                                         const OpenOptions& options) {
  try {
    auto writer = std::make_unique<pqxx::connection>(uri);
    auto version = Migrate(uri, *writer, options);
    if (!version.ok()) return version.status();
    auto reader = std::make_unique<pqxx::connection>(uri);
    return std::unique_ptr<Store>(
        new PostgresStore(uri, std::move(writer), std::move(reader), *version));
  } catch (const std::exception& error) {
    return Refused(Shown(uri), absl::StrCat("cannot be opened (PostgreSQL: ", error.what(), ")"));
  }
}

}  // namespace armbench::store
