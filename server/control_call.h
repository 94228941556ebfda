#pragma once
// The Control RPC: a simulation whose controller is the client's (server/remote_controller.h),
// run in lockstep with it. One reactor per call on gRPC's callback API; the run itself is a task
// on the service's worker pool, which hands each observation to the reactor and waits (a
// condition variable the reactor's completions signal, the tick timeout its deadline) for the
// answer. No thread of its own, no poll.

#include "grpcpp/support/byte_buffer.h"
#include "server/call_deps.h"
#include "grpcpp/support/server_callback.h"

namespace armbench::server {

/// A new Control call's reactor (gRPC deletes nothing: the reactor deletes itself once the call
/// is done and its run has ended). Messages are parsed from their bytes, so a string that is not
/// UTF-8 is refused naming its field (config/request_parsing.h). `deps` outlive the call.
grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* StartControlCall(
    const CallDeps& deps, grpc::CallbackServerContext* context);

}  // namespace armbench::server
