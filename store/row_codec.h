#pragma once
// What both backends store of a run besides its columns: the messages, serialized, and the
// samples, compressed (zlib).

#include <string>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::store {

/// The run's chunks as one zlib-compressed serialized GetRunResponse holding only them; empty
/// when the run has none.
std::string CompressChunks(const v1::GetRunResponse& run);
/// The chunks back into `run`; DATA_LOSS naming the run when they do not decompress or parse.
absl::Status DecompressChunks(const std::string& bytes, v1::GetRunResponse* run);

/// `message` parsed from `bytes`; DATA_LOSS naming the run and the column otherwise.
absl::Status ParseColumn(const std::string& bytes, const std::string& run_id, const char* column,
                         google::protobuf::Message* message);

}  // namespace armbench::store
