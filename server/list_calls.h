#pragma once
// The catalogue RPCs: ListPresets, ListModels and ListControllers, answered inline (no worker:
// they read static tables).

#include "armbench/v1/armbench.pb.h"
#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/server_callback.h"
#include "server/call_deps.h"

namespace armbench::server {

// `calls`: where each call's end is counted (Answered).
grpc::ServerUnaryReactor* ListPresetsCall(const ServingState& serving, CallRegistry& calls,
                                          v1::ListPresetsResponse* response);
grpc::ServerUnaryReactor* ListModelsCall(const ServingState& serving, CallRegistry& calls,
                                         v1::ListModelsResponse* response);
/// `request`: the ListControllersRequest's bytes, parsed with field-named errors.
grpc::ServerUnaryReactor* ListControllersCall(const ServingState& serving, CallRegistry& calls,
                                              const grpc::ByteBuffer& request,
                                              grpc::ByteBuffer* response);

/// A unary call's reactor finished at once with `status`, whose end is counted
/// (CallRegistry::NoteCallEnded: a flood of such calls arms the memory check as any other's).
grpc::ServerUnaryReactor* Answered(CallRegistry& calls, grpc::Status status);

}  // namespace armbench::server
