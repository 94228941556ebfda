#pragma once
// The Sweep RPC: many summary-only runs (a study's points) on the worker pool, each streamed as
// it finishes.

#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/server_callback.h"
#include "server/call_deps.h"

namespace armbench::server {

/// The call's reactor. `request`: the SweepRequest's bytes, parsed here with field-named errors
/// (config/request_parsing.h). Every run is bounded (the call's physics steps too:
/// --max-sweep-steps), resolved and validated before any starts, without holding a slot of the
/// pool; the call then keeps at most --workers of its runs admitted at a time, taking a slot as
/// the pool frees one (WorkerPool::NotifyWhenRoom), never while a write waits on its client.
grpc::ServerWriteReactor<grpc::ByteBuffer>* StartSweepCall(const CallDeps& deps,
                                                          grpc::CallbackServerContext* context,
                                                          const grpc::ByteBuffer& request);

}  // namespace armbench::server
