#pragma once
// The catalogue RPCs: ListPresets, ListModels and ListControllers, answered inline (no worker:
// they read static tables).

#include "armbench/v1/armbench.pb.h"
#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/server_callback.h"
#include "server/call_deps.h"

namespace armbench::server {

grpc::ServerUnaryReactor* ListPresetsCall(const ServingState& serving,
                                          grpc::CallbackServerContext* context,
                                          v1::ListPresetsResponse* response);
grpc::ServerUnaryReactor* ListModelsCall(const ServingState& serving,
                                         grpc::CallbackServerContext* context,
                                         v1::ListModelsResponse* response);
/// `request`: the ListControllersRequest's bytes, parsed with field-named errors.
grpc::ServerUnaryReactor* ListControllersCall(const ServingState& serving,
                                              grpc::CallbackServerContext* context,
                                              const grpc::ByteBuffer& request,
                                              grpc::ByteBuffer* response);

/// A unary call's reactor finished at once with `status` (gRPC's default reactor).
grpc::ServerUnaryReactor* Answered(grpc::CallbackServerContext* context, grpc::Status status);

}  // namespace armbench::server
