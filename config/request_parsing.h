#pragma once
// Requests parsed from their bytes with errors that name the field: proto3 refuses a string
// that is not UTF-8, and gRPC's generated handlers turn that into INTERNAL with no message.

#include <cstddef>
#include <optional>
#include <string_view>

#include "absl/status/status.h"
#include "google/protobuf/message.h"
#include "grpcpp/support/byte_buffer.h"

namespace armbench::config {

/// The first byte offset at which `text` stops being valid UTF-8, or nullopt when it is valid.
std::optional<std::size_t> FirstInvalidUtf8(std::string_view text);

/// Parses `bytes` into `out`. INVALID_ARGUMENT naming the first string field that is not valid
/// UTF-8 ("faults.actuators[0].segments[2].rho: must be valid UTF-8, byte 3 is not"), or
/// saying the bytes are not a `<type>` message at all.
absl::Status ParseRequest(std::string_view bytes, google::protobuf::Message* out);
/// The same from a received gRPC message.
absl::Status ParseRequest(const grpc::ByteBuffer& buffer, google::protobuf::Message* out);

}  // namespace armbench::config
