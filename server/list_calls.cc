#include "server/list_calls.h"

#include "config/controller_proto.h"
#include "config/request_parsing.h"
#include "config/urdf_models.h"
#include "scenarios/presets.h"
#include "server/run_stream.h"
#include "server/status.h"

namespace armbench::server {

grpc::ServerUnaryReactor* Answered(grpc::CallbackServerContext* context, grpc::Status status) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(std::move(status));
  return reactor;
}

grpc::ServerUnaryReactor* ListPresetsCall(const ServingState& serving,
                                          grpc::CallbackServerContext* context,
                                          v1::ListPresetsResponse* response) {
  if (serving.draining()) return Answered(context, Unavailable());
  for (const scenarios::Scenario& preset : scenarios::Presets()) {
    *response->add_presets() = config::PresetToProto(preset);
  }
  return Answered(context, grpc::Status::OK);
}

grpc::ServerUnaryReactor* ListModelsCall(const ServingState& serving,
                                         grpc::CallbackServerContext* context,
                                         v1::ListModelsResponse* response) {
  if (serving.draining()) return Answered(context, Unavailable());
  *response = config::DescribeModels();
  return Answered(context, grpc::Status::OK);
}

grpc::ServerUnaryReactor* ListControllersCall(const ServingState& serving,
                                              grpc::CallbackServerContext* context,
                                              const grpc::ByteBuffer& bytes,
                                              grpc::ByteBuffer* response) {
  v1::ListControllersRequest request;
  if (absl::Status s = config::ParseRequest(bytes, &request); !s.ok()) {
    return Answered(context, ToGrpc(s));
  }
  if (serving.draining()) return Answered(context, Unavailable());
  if (!request.preset().empty()) {
    auto preset = scenarios::FindPreset(request.preset());
    if (!preset.ok()) return Answered(context, ToGrpc(preset.status()));
  }
  *response = Serialized(config::DescribeControllers(request.preset()));
  return Answered(context, grpc::Status::OK);
}

}  // namespace armbench::server
