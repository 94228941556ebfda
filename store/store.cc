#include "store/store.h"

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "store/postgres_store.h"
#include "store/schema.h"
#include "store/sqlite_store.h"

namespace armbench::store {

int CurrentSchemaVersion() { return Migrations("BLOB").back().version; }

absl::StatusOr<std::unique_ptr<Store>> Store::Open(const std::string& url,
                                                   const OpenOptions& options) {
  if (url.empty()) return absl::InvalidArgumentError("--store: must name a file or a postgresql:// URI");
  if (absl::StartsWith(url, "postgresql://") || absl::StartsWith(url, "postgres://")) {
    return OpenPostgresStore(url, options);
  }
  return OpenSqliteStore(url, options);
}

}  // namespace armbench::store
