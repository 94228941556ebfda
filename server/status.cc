#include "server/status.h"

#include <string_view>
#include <utility>

#include "absl/strings/str_cat.h"

#ifndef ARMBENCH_VERSION
#define ARMBENCH_VERSION "unknown"
#endif

namespace armbench::server {

std::string ServerVersion() { return absl::StrCat("armbench ", ARMBENCH_VERSION); }

std::string CappedMessage(std::string message) {
  static constexpr std::string_view kEllipsis = "…";
  if (message.size() <= kMaxStatusMessageBytes) return message;
  std::size_t end = kMaxStatusMessageBytes - kEllipsis.size();
  while (end > 0 && (static_cast<unsigned char>(message[end]) & 0xC0) == 0x80) --end;
  message.resize(end);
  message += kEllipsis;
  return message;
}

grpc::Status Error(grpc::StatusCode code, std::string message) {
  return grpc::Status(code, CappedMessage(std::move(message)));
}

// absl and gRPC share the canonical status codes, number for number.
grpc::Status ToGrpc(const absl::Status& s) {
  return Error(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()));
}

grpc::Status Unavailable() {
  return grpc::Status(grpc::StatusCode::UNAVAILABLE, "armbench-server is shutting down");
}

}  // namespace armbench::server
