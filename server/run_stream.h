#pragma once
// The stream of a Simulate or Compare call: its runs admitted onto the worker pool, built, run
// there, and their headers, chunks and summaries written by the call's reactor.

#include <vector>

#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/server_callback.h"
#include "server/call_deps.h"
#include "server/run_builder.h"

namespace armbench::server {

/// The reactor of a streaming call whose runs are `planned` (validated, not admitted): the
/// connection's share and the pool's slots for all of them or none (beyond them:
/// RESOURCE_EXHAUSTED at once), then the simulations are built, then every header is written,
/// then what the runs queue, one write at a time (the next on OnWriteDone), then the status.
/// The runs compute on the pool's workers; a run whose stream is full parks its worker until
/// the writer makes room. `Response`: v1::SimulateResponse or v1::CompareResponse (tagged with
/// the run's label). Deletes itself once done.
template <class Response>
grpc::ServerWriteReactor<grpc::ByteBuffer>* StartRunStream(const CallDeps& deps,
                                                          grpc::CallbackServerContext* context,
                                                          std::vector<PlannedRun> planned,
                                                          bool summary_only);

/// A streaming call's reactor that ends at once with `status` (a refused request); counts the
/// call's end (CallRegistry::NoteCallEnded) once done.
grpc::ServerWriteReactor<grpc::ByteBuffer>* FinishedStream(CallRegistry& calls,
                                                          grpc::Status status);

/// `message` as the bytes a raw (ByteBuffer) method writes.
grpc::ByteBuffer Serialized(const google::protobuf::MessageLite& message);

}  // namespace armbench::server
