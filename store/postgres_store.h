#pragma once
// The PostgreSQL backend of Store (libpqxx): the schema and the queries of store/schema.h on a
// shared server, so several armbench-server replicas write one store. Migrations run under an
// advisory lock (one replica migrates, the others wait for it, at most the lock timeout).

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "store/store.h"

namespace armbench::store {

/// `uri`: a libpq connection URI ("postgresql://user@host/db", "postgresql:///db?host=/sock").
absl::StatusOr<std::unique_ptr<Store>> OpenPostgresStore(const std::string& uri,
                                                         const OpenOptions& options);

}  // namespace armbench::store
