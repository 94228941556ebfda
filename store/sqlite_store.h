#pragma once
// The SQLite backend of Store: one file in WAL mode (readers beside the writer; a committed
// transaction survives the process being killed), a connection for writes and one for reads.

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "store/store.h"

namespace armbench::store {

absl::StatusOr<std::unique_ptr<Store>> OpenSqliteStore(const std::string& path,
                                                       const OpenOptions& options);

}  // namespace armbench::store
