#pragma once
// The Stability RPC: the step-size study (sim/stability.h) of each requested controller, its dt
// study and its control-period study run as separate tasks on the service's worker pool, at most
// --workers of them at a time.

#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/server_callback.h"
#include "server/call_deps.h"

namespace armbench::server {

/// The call's reactor. `request`: the StabilityRequest's bytes, parsed with field-named errors;
/// it is bounded (deps.limits, before its `set` entries are parsed and after), resolved and
/// its cost checked (errors name its fields: "runs[1].controller…", "dt.high: …"); a window of
/// at most --workers slots is admitted (RESOURCE_EXHAUSTED when it does not fit now, or when
/// the connection holds its share already) before any simulation is built; every run is
/// validated; the studies run through the window in turn (WorkerPool::SubmitThrough) and the
/// last one to end fills `response` and finishes the call. A cancel by the server is
/// UNAVAILABLE; a throw inside a study (deps.run_hook is called first with the study's name)
/// ends the call INTERNAL; whichever way the call ends, it finishes only once no study runs.
grpc::ServerUnaryReactor* StartStabilityCall(const CallDeps& deps,
                                             grpc::CallbackServerContext* context,
                                             const grpc::ByteBuffer& request,
                                             grpc::ByteBuffer* response);

}  // namespace armbench::server
