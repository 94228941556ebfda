#pragma once
// The statuses the service answers with: capped messages, absl → gRPC, the shutdown answer.

#include <cstddef>
#include <string>

#include "absl/status/status.h"
#include "grpcpp/server_context.h"
#include "grpcpp/support/status.h"

namespace armbench::server {

/// The server's version string ("armbench 0.1.0").
std::string ServerVersion();

/// The longest status message a call returns [bytes]: gRPC sends it in a header, and headers
/// beyond 8 KiB reach the client as RESOURCE_EXHAUSTED instead of the error itself.
inline constexpr std::size_t kMaxStatusMessageBytes = 1024;
/// `message` cut to kMaxStatusMessageBytes (at a UTF-8 character boundary, ending in "…").
std::string CappedMessage(std::string message);
/// A status with the message capped (what a call sends must fit in gRPC's header limit).
grpc::Status Error(grpc::StatusCode code, std::string message);
/// The gRPC status for `s`: the same code, the message capped.
grpc::Status ToGrpc(const absl::Status& s);
/// UNAVAILABLE: the server is shutting down.
grpc::Status Unavailable();

/// Cancels the call at once with `status`: its code and message are what the client gets
/// (ServerContext::TryCancel sends only "Cancelled on the server side"), and a Read or Write the
/// handler is blocked in returns false. Thread-safe, like TryCancel; the handler's own returned
/// status is then dropped by gRPC, so it should return the same. The call must not have ended.
void CancelWithStatus(grpc::ServerContext* context, const grpc::Status& status);
/// The same for a callback API call: its pending read or write completes with false, OnCancel
/// runs, and the reactor's own Finish (still required) is dropped.
void CancelWithStatus(grpc::CallbackServerContext* context, const grpc::Status& status);

}  // namespace armbench::server
