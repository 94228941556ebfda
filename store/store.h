#pragma once
// The results store: every run a server ended, with its provenance, tags, request, summary,
// metrics (one row each, so a query can read one metric) and, optionally, its samples.
//
// One interface over one schema (store/schema.h: the tables, the forward migrations and the
// parameterized queries both backends run): SQLite (a file path; WAL mode) and PostgreSQL
// (postgresql://…). Open refuses a store it cannot trust: not an armbench store (corrupt, or
// another program's database), of a newer schema version than this armbench's, or locked by
// another process for longer than the lock timeout.
//
// Thread safety: every method may be called from any thread; writes are serialized, reads run
// beside them (SQLite's WAL readers do not wait on its writer).

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::store {

/// The schema version this armbench writes (store/schema.cc's migrations).
int CurrentSchemaVersion();

struct OpenOptions {
  /// How long Open waits for another process's lock before it refuses the store.
  absl::Duration lock_timeout{absl::Seconds(5)};
};

/// A page of ListRuns: after which run (the previous page's last) and how many.
struct PageStart {
  std::string start_time;  ///< empty: the first page
  std::string run_id;
};

class Store {
 public:
  virtual ~Store() = default;

  /// Opens (creating or migrating forward) the store at `url`: a file path, or a
  /// postgresql:// connection URI. The message of a refusal names the store and says why.
  static absl::StatusOr<std::unique_ptr<Store>> Open(const std::string& url,
                                                     const OpenOptions& options = {});

  /// Stores `runs` in one transaction: all or none. A run's entry().run_id is its key.
  virtual absl::Status Put(std::span<const v1::GetRunResponse> runs) = 0;
  /// Runs the filter matches, newest first (start time, then id), after `start`, at most
  /// `limit`. The filter is taken as checked (store/run_queries.h).
  virtual absl::StatusOr<std::vector<v1::StoredRunEntry>> List(const v1::RunFilter& filter,
                                                               const PageStart& start,
                                                               int limit) = 0;
  /// The run stored under `run_id`; NOT_FOUND naming it otherwise.
  virtual absl::StatusOr<v1::GetRunResponse> Get(const std::string& run_id) = 0;
  /// Deletes the runs the filter matches; how many.
  virtual absl::StatusOr<std::int64_t> Delete(const v1::RunFilter& filter) = 0;
  /// Deletes the runs that started before `time` (--store-retention); how many.
  virtual absl::StatusOr<std::int64_t> DeleteStartedBefore(absl::Time time) = 0;
  /// The schema version of the open store.
  virtual int schema_version() const = 0;
};

}  // namespace armbench::store
