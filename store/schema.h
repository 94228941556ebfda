#pragma once
// The store's schema and queries, one text for both backends (SQLite and PostgreSQL): the
// tables, the forward migrations from each schema version to the next, and the queries, whose
// every value is a parameter ($1, $2, …; both engines bind them by that name).

#include <string>
#include <vector>

#include "armbench/v1/armbench.pb.h"
#include "store/store.h"

namespace armbench::store {

/// The statements that bring a store of schema version `version - 1` to `version`. A store of
/// version 0 has no tables. `blob` is the backend's binary type (BLOB, BYTEA).
struct Migration {
  int version;
  std::vector<std::string> statements;
};
std::vector<Migration> Migrations(const std::string& blob);

/// The table that records a store's schema version (one row); its absence: an empty database
/// (version 0) or, beside other tables, not an armbench store.
inline constexpr char kVersionTable[] = "armbench_schema";

/// A statement and its parameters, in order ($1 is params[0]).
struct Query {
  std::string sql;
  std::vector<std::string> params;
};

/// SELECT entry FROM runs: the filter's runs after `start`, newest first, at most `limit`.
Query ListQuery(const v1::RunFilter& filter, const PageStart& start, int limit);
/// DELETE FROM runs: the filter's runs (their tags and metrics go with them).
Query DeleteQuery(const v1::RunFilter& filter);

}  // namespace armbench::store
