#pragma once
// The Simulate RPC: one run, validated (sizes before anything is resolved, costs before
// admission), then streamed by server/run_stream.h.

#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/server_callback.h"
#include "server/call_deps.h"

namespace armbench::server {

/// The call's reactor. `request`: the SimulateRequest's bytes, parsed here with field-named
/// errors (config/request_parsing.h: bad UTF-8 names its field).
grpc::ServerWriteReactor<grpc::ByteBuffer>* StartSimulateCall(const CallDeps& deps,
                                                             grpc::CallbackServerContext* context,
                                                             const grpc::ByteBuffer& request);

}  // namespace armbench::server
