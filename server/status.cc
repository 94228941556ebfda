#include "server/status.h"

#include <string_view>
#include <utility>

#include "absl/strings/str_cat.h"
#include "grpc/grpc.h"
#include "spdlog/spdlog.h"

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

// What TryCancel does (gRPC 1.51, server_context.cc: grpc_call_cancel_with_status on the call,
// after the cancel interceptors, of which this server has none) with the status of our choice:
// the transport sends it as the call's trailers before it resets the stream
// (tests/server/control_call_test.cc checks the message arrives, in-process and over TCP).
namespace {
void CancelCallWithStatus(grpc_call* call, const grpc::Status& status) {
  const grpc_call_error error = grpc_call_cancel_with_status(
      call, static_cast<grpc_status_code>(status.error_code()), status.error_message().c_str(),
      nullptr);
  if (error != GRPC_CALL_OK) spdlog::error("cancelling a call failed: grpc_call_error {}", error);
}
}  // namespace

void CancelWithStatus(grpc::ServerContext* context, const grpc::Status& status) {
  CancelCallWithStatus(context->c_call(), status);
}

void CancelWithStatus(grpc::CallbackServerContext* context, const grpc::Status& status) {
  CancelCallWithStatus(context->c_call(), status);
}

}  // namespace armbench::server
