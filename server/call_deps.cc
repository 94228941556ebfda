#include "server/call_deps.h"

#include "absl/strings/str_format.h"
#include "base/check.h"
#include "server/status.h"

namespace armbench::server {

std::string ServingState::CancelDetail(const Call& call) const {
  if (call.stalled) {
    return absl::StrFormat(
        "stalled: the client's HTTP/2 receive window stayed closed for %.1f s "
        "(--stall-timeout %s s)",
        call.stalled_for_s.load(), base::Shortest(stall_timeout_));
  }
  if (call.aborted) {
    return "the server is shutting down; the stream did not end after its grace period";
  }
  if (cancel_all()) return "the server is shutting down (--grace-period over)";
  return "";
}

grpc::Status ServingState::EndStatus(const Call& call, grpc::ServerContextBase* context) const {
  if (call.stalled) {
    return Error(grpc::StatusCode::CANCELLED,
                 absl::StrFormat("cancelled: the client's HTTP/2 receive window stayed "
                                 "closed for %.1f s (--stall-timeout %s s)",
                                 call.stalled_for_s.load(), base::Shortest(stall_timeout_)));
  }
  if (call.aborted) return Unavailable();
  if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
  if (cancel_all()) return Unavailable();
  return grpc::Status::OK;
}

grpc::Status ServingState::BuildFailure(const absl::Status& status) const {
  if (absl::IsCancelled(status) && cancel_all()) return Unavailable();
  return ToGrpc(status);
}

std::function<bool()> ServingState::Stopping(grpc::ServerContextBase* context) const {
  return [this, context] { return cancel_all() || context->IsCancelled(); };
}

grpc::Status ServingState::FinalStatus(const absl::Status& failure, const Call& call,
                                       grpc::ServerContextBase* context) const {
  return failure.ok() ? EndStatus(call, context) : ToGrpc(failure);
}

}  // namespace armbench::server
