#include "store/sqlite_store.h"

#include <sqlite3.h>

#include <filesystem>
#include <mutex>

#include "absl/cleanup/cleanup.h"
#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "store/provenance.h"
#include "store/row_codec.h"
#include "store/schema.h"

namespace armbench::store {
namespace {

struct CloseDb {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
using Db = std::unique_ptr<sqlite3, CloseDb>;
struct FinalizeStatement {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Statement = std::unique_ptr<sqlite3_stmt, FinalizeStatement>;

class SqliteStore final : public Store {
 public:
  static absl::StatusOr<std::unique_ptr<Store>> Open(const std::string& path,
                                                     const OpenOptions& options);

  absl::Status Put(std::span<const v1::GetRunResponse> runs) override;
  absl::StatusOr<std::vector<v1::StoredRunEntry>> List(const v1::RunFilter& filter,
                                                       const PageStart& start,
                                                       int limit) override;
  absl::StatusOr<v1::GetRunResponse> Get(const std::string& run_id) override;
  absl::StatusOr<std::int64_t> Delete(const v1::RunFilter& filter) override;
  absl::StatusOr<std::int64_t> DeleteStartedBefore(absl::Time time) override;
  int schema_version() const override { return version_; }

 private:
  SqliteStore(std::string path, Db writer, Db reader, int version)
      : path_(std::move(path)), writer_(std::move(writer)), reader_(std::move(reader)),
        version_(version) {}

  // An error naming the store and the failing step, with SQLite's message.
  absl::Status Failed(sqlite3* db, const std::string& what) const {
    return absl::InternalError(
        absl::StrCat("store ", path_, ": ", what, ": ", sqlite3_errmsg(db)));
  }
  absl::StatusOr<Statement> Prepare(sqlite3* db, const Query& query) const;
  absl::StatusOr<std::int64_t> Execute(const Query& query);

  const std::string path_;
  std::mutex write_mu_;
  Db writer_;  // guarded by write_mu_
  std::mutex read_mu_;
  Db reader_;  // guarded by read_mu_
  const int version_;
};

// A statement with no parameters and no rows, on `db`.
int Exec(sqlite3* db, const std::string& sql) {
  return sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr);
}

absl::Status Refused(const std::string& path, const std::string& why) {
  return absl::FailedPreconditionError(absl::StrCat("store ", path, ": ", why));
}

// The refusal for an SQLite error while opening: locked, not a database, or else.
absl::Status OpenError(const std::string& path, sqlite3* db, int code,
                       const OpenOptions& options) {
  const int primary = code & 0xff;
  if (primary == SQLITE_BUSY || primary == SQLITE_LOCKED) {
    return Refused(path, absl::StrCat("locked by another process (waited ",
                                      absl::FormatDuration(options.lock_timeout),
                                      "); is another armbench-server using it?"));
  }
  if (primary == SQLITE_NOTADB || primary == SQLITE_CORRUPT) {
    return Refused(path, absl::StrCat("not an armbench store, or corrupt (SQLite: ",
                                      sqlite3_errmsg(db), ")"));
  }
  return Refused(path, absl::StrCat("cannot be opened (SQLite: ", sqlite3_errmsg(db), ")"));
}

absl::StatusOr<Db> Connect(const std::string& path, const OpenOptions& options) {
  sqlite3* raw = nullptr;
  const int code = sqlite3_open_v2(path.c_str(), &raw,
                                   SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE |
                                       SQLITE_OPEN_NOMUTEX,
                                   nullptr);
  Db db(raw);
  if (code != SQLITE_OK) return OpenError(path, db.get(), code, options);
  sqlite3_extended_result_codes(db.get(), 1);
  sqlite3_busy_timeout(db.get(),
                       static_cast<int>(absl::ToInt64Milliseconds(options.lock_timeout)));
  // WAL: readers beside the writer, and a commit is in the file before COMMIT returns, so a
  // killed process loses no committed run; NORMAL syncs at checkpoints (a power cut may lose
  // the last commits, a crash or SIGKILL none). Foreign keys: a run's tags and metrics go with
  // it.
  for (const char* pragma :
       {"PRAGMA journal_mode = WAL", "PRAGMA synchronous = NORMAL", "PRAGMA foreign_keys = ON"}) {
    if (int c = Exec(db.get(), pragma); c != SQLITE_OK) {
      return OpenError(path, db.get(), c, options);
    }
  }
  return db;
}

// The store's schema version: 0 for an empty database; a refusal for another program's.
absl::StatusOr<int> ReadVersion(const std::string& path, sqlite3* db,
                                const OpenOptions& options) {
  sqlite3_stmt* raw = nullptr;
  int code = sqlite3_prepare_v2(
      db, "SELECT name FROM sqlite_master WHERE type = 'table'", -1, &raw, nullptr);
  Statement tables(raw);
  if (code != SQLITE_OK) return OpenError(path, db, code, options);
  bool any = false, versioned = false;
  while ((code = sqlite3_step(tables.get())) == SQLITE_ROW) {
    any = true;
    const auto* name = reinterpret_cast<const char*>(sqlite3_column_text(tables.get(), 0));
    versioned = versioned || std::string(name) == kVersionTable;
  }
  if (code != SQLITE_DONE) return OpenError(path, db, code, options);
  if (!versioned) {
    if (any) return Refused(path, "not an armbench store (a database without its armbench_schema table)");
    return 0;
  }
  code = sqlite3_prepare_v2(db, "SELECT version FROM armbench_schema", -1, &raw, nullptr);
  Statement version(raw);
  if (code != SQLITE_OK) return OpenError(path, db, code, options);
  if (sqlite3_step(version.get()) != SQLITE_ROW) {
    return Refused(path, "corrupt: its armbench_schema table holds no version");
  }
  return sqlite3_column_int(version.get(), 0);
}

absl::StatusOr<int> Migrate(const std::string& path, sqlite3* db, const OpenOptions& options) {
  // IMMEDIATE: the version read and the migration are one step, whoever else opens the file.
  if (int c = Exec(db, "BEGIN IMMEDIATE"); c != SQLITE_OK) return OpenError(path, db, c, options);
  absl::Cleanup rollback = [db] { Exec(db, "ROLLBACK"); };
  auto version = ReadVersion(path, db, options);
  if (!version.ok()) return version.status();
  if (*version > CurrentSchemaVersion()) {
    return Refused(path, absl::StrCat("schema version ", *version, " is newer than this armbench's (",
                                      CurrentSchemaVersion(), "): use a newer armbench"));
  }
  for (const Migration& migration : Migrations("BLOB")) {
    if (migration.version <= *version) continue;
    for (const std::string& statement : migration.statements) {
      if (int c = Exec(db, statement); c != SQLITE_OK) {
        return Refused(path, absl::StrCat("migration to schema version ", migration.version,
                                          " failed (SQLite: ", sqlite3_errmsg(db), ")"));
      }
    }
    const std::string set =
        absl::StrCat("UPDATE armbench_schema SET version = ", migration.version);
    if (int c = Exec(db, set); c != SQLITE_OK) return OpenError(path, db, c, options);
  }
  if (int c = Exec(db, "COMMIT"); c != SQLITE_OK) return OpenError(path, db, c, options);
  std::move(rollback).Cancel();
  return CurrentSchemaVersion();
}

absl::StatusOr<std::unique_ptr<Store>> SqliteStore::Open(const std::string& path,
                                                         const OpenOptions& options) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    return Refused(path, "is a directory, not a store file");
  }
  auto writer = Connect(path, options);
  if (!writer.ok()) return writer.status();
  auto version = Migrate(path, writer->get(), options);
  if (!version.ok()) return version.status();
  auto reader = Connect(path, options);
  if (!reader.ok()) return reader.status();
  return std::unique_ptr<Store>(
      new SqliteStore(path, *std::move(writer), *std::move(reader), *version));
}

absl::StatusOr<Statement> SqliteStore::Prepare(sqlite3* db, const Query& query) const {
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db, query.sql.c_str(), -1, &raw, nullptr) != SQLITE_OK) {
    return Failed(db, "a query failed to prepare");
  }
  Statement statement(raw);
  for (std::size_t i = 0; i < query.params.size(); ++i) {
    const int index =
        sqlite3_bind_parameter_index(statement.get(), absl::StrCat("$", i + 1).c_str());
    if (index == 0) continue;  // a parameter the statement reads under an earlier name
    sqlite3_bind_text(statement.get(), index, query.params[i].data(),
                      static_cast<int>(query.params[i].size()), SQLITE_TRANSIENT);
  }
  return statement;
}

absl::StatusOr<std::int64_t> SqliteStore::Execute(const Query& query) {
  std::lock_guard lock(write_mu_);
  auto statement = Prepare(writer_.get(), query);
  if (!statement.ok()) return statement.status();
  if (sqlite3_step(statement->get()) != SQLITE_DONE) return Failed(writer_.get(), "delete");
  return sqlite3_changes64(writer_.get());
}

void BindText(sqlite3_stmt* s, int index, const std::string& text) {
  sqlite3_bind_text(s, index, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT);
}
void BindBlob(sqlite3_stmt* s, int index, const std::string& bytes) {
  sqlite3_bind_blob(s, index, bytes.data(), static_cast<int>(bytes.size()), SQLITE_TRANSIENT);
}

absl::Status SqliteStore::Put(std::span<const v1::GetRunResponse> runs) {
  std::lock_guard lock(write_mu_);
  sqlite3* db = writer_.get();
  const auto prepare = [&](const char* sql) -> absl::StatusOr<Statement> {
    return Prepare(db, Query{sql, {}});
  };
  auto insert_run = prepare(
      "INSERT INTO runs (id, server_run_id, start_time, end_time, preset, controller, label, "
      "reason, git_commit, run_group, entry, header, summary, chunks) "
      "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14)");
  auto insert_tag = prepare("INSERT INTO run_tags (run_id, key, value) VALUES ($1, $2, $3)");
  auto insert_metric =
      prepare("INSERT INTO run_metrics (run_id, name, value) VALUES ($1, $2, $3)");
  for (const auto* s : {&insert_run, &insert_tag, &insert_metric}) {
    if (!s->ok()) return s->status();
  }
  if (Exec(db, "BEGIN IMMEDIATE") != SQLITE_OK) return Failed(db, "begin");
  absl::Cleanup rollback = [db] { Exec(db, "ROLLBACK"); };
  for (const v1::GetRunResponse& run : runs) {
    const v1::StoredRunEntry& e = run.entry();
    sqlite3_stmt* s = insert_run->get();
    sqlite3_reset(s);
    BindText(s, 1, e.run_id());
    BindText(s, 2, e.server_run_id());
    BindText(s, 3, e.start_time());
    BindText(s, 4, e.end_time());
    BindText(s, 5, e.preset());
    BindText(s, 6, e.controller());
    BindText(s, 7, e.label());
    sqlite3_bind_int(s, 8, e.reason());
    BindText(s, 9, e.provenance().git_commit());
    BindText(s, 10, e.group());
    BindBlob(s, 11, e.SerializeAsString());
    BindBlob(s, 12, run.header().SerializeAsString());
    BindBlob(s, 13, run.summary().SerializeAsString());
    if (const std::string chunks = CompressChunks(run); chunks.empty()) {
      sqlite3_bind_null(s, 14);  // no samples stored
    } else {
      BindBlob(s, 14, chunks);
    }
    if (sqlite3_step(s) != SQLITE_DONE) return Failed(db, absl::StrCat("storing run ", e.run_id()));
    for (const auto& [key, value] : e.tags()) {
      sqlite3_stmt* t = insert_tag->get();
      sqlite3_reset(t);
      BindText(t, 1, e.run_id());
      BindText(t, 2, key);
      BindText(t, 3, value);
      if (sqlite3_step(t) != SQLITE_DONE) return Failed(db, "storing a tag");
    }
    for (const auto& [name, value] : e.metrics()) {
      sqlite3_stmt* m = insert_metric->get();
      sqlite3_reset(m);
      BindText(m, 1, e.run_id());
      BindText(m, 2, name);
      sqlite3_bind_double(m, 3, value);
      if (sqlite3_step(m) != SQLITE_DONE) return Failed(db, "storing a metric");
    }
  }
  if (Exec(db, "COMMIT") != SQLITE_OK) return Failed(db, "commit");
  std::move(rollback).Cancel();
  return absl::OkStatus();
}

std::string Blob(sqlite3_stmt* s, int column) {
  const void* data = sqlite3_column_blob(s, column);
  const int size = sqlite3_column_bytes(s, column);
  return data == nullptr ? std::string() : std::string(static_cast<const char*>(data), size);
}

absl::StatusOr<std::vector<v1::StoredRunEntry>> SqliteStore::List(const v1::RunFilter& filter,
                                                                   const PageStart& start,
                                                                   int limit) {
  std::lock_guard lock(read_mu_);
  auto statement = Prepare(reader_.get(), ListQuery(filter, start, limit));
  if (!statement.ok()) return statement.status();
  std::vector<v1::StoredRunEntry> entries;
  int code;
  while ((code = sqlite3_step(statement->get())) == SQLITE_ROW) {
    v1::StoredRunEntry& entry = entries.emplace_back();
    if (auto s = ParseColumn(Blob(statement->get(), 0), "?", "entry", &entry); !s.ok()) return s;
  }
  if (code != SQLITE_DONE) return Failed(reader_.get(), "listing runs");
  return entries;
}

absl::StatusOr<v1::GetRunResponse> SqliteStore::Get(const std::string& run_id) {
  std::lock_guard lock(read_mu_);
  auto statement = Prepare(
      reader_.get(),
      Query{"SELECT entry, header, summary, chunks FROM runs WHERE id = $1", {run_id}});
  if (!statement.ok()) return statement.status();
  sqlite3_stmt* s = statement->get();
  const int code = sqlite3_step(s);
  if (code == SQLITE_DONE) {
    return absl::NotFoundError(absl::StrCat("run_id: no stored run '", run_id, "'"));
  }
  if (code != SQLITE_ROW) return Failed(reader_.get(), "reading a run");
  v1::GetRunResponse run;
  if (auto st = ParseColumn(Blob(s, 0), run_id, "entry", run.mutable_entry()); !st.ok()) return st;
  if (auto st = ParseColumn(Blob(s, 1), run_id, "header", run.mutable_header()); !st.ok()) return st;
  if (auto st = ParseColumn(Blob(s, 2), run_id, "summary", run.mutable_summary()); !st.ok()) {
    return st;
  }
  if (auto st = DecompressChunks(Blob(s, 3), &run); !st.ok()) return st;
  return run;
}

absl::StatusOr<std::int64_t> SqliteStore::Delete(const v1::RunFilter& filter) {
  return Execute(DeleteQuery(filter));
}

absl::StatusOr<std::int64_t> SqliteStore::DeleteStartedBefore(absl::Time time) {
  return Execute(Query{"DELETE FROM runs WHERE start_time < $1", {IsoTimeUtc(time)}});
}

}  // namespace

absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(const std::string& path,
                                                       const OpenOptions& options) {
  return SqliteStore::Open(path, options);
}

}  // namespace armbench::store
