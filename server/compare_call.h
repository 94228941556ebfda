#pragma once
// The Compare RPC: several controllers on one scenario, validated as Simulate's run is, admitted
// together (all of its runs or none), then streamed by server/run_stream.h.

#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/server_callback.h"
#include "server/call_deps.h"

namespace armbench::server {

/// The call's reactor. `request`: the CompareRequest's bytes, parsed here with field-named
/// errors (config/request_parsing.h).
grpc::ServerWriteReactor<grpc::ByteBuffer>* StartCompareCall(const CallDeps& deps,
                                                            grpc::CallbackServerContext* context,
                                                            const grpc::ByteBuffer& request);

}  // namespace armbench::server
