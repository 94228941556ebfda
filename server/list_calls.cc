#include "server/list_calls.h"

#include "config/controller_proto.h"
#include "config/request_parsing.h"
#include "config/urdf_models.h"
#include "scenarios/presets.h"
#include "server/run_stream.h"
#include "server/status.h"

namespace armbench::server {

namespace {

// gRPC's default reactor has no OnDone of ours; this one counts the call's end there.
class AnsweredCall final : public grpc::ServerUnaryReactor {
 public:
  AnsweredCall(CallRegistry& calls, grpc::Status status) : calls_(calls) {
    Finish(std::move(status));
  }
  void OnDone() override {
    calls_.NoteCallEnded();
    delete this;
  }

 private:
  CallRegistry& calls_;
};

}  // namespace

grpc::ServerUnaryReactor* Answered(CallRegistry& calls, grpc::Status status) {
  return new AnsweredCall(calls, std::move(status));
}

grpc::ServerUnaryReactor* ListPresetsCall(const ServingState& serving,
                                          CallRegistry& calls,
                                          v1::ListPresetsResponse* response) {
  if (serving.draining()) return Answered(calls, Unavailable());
  for (const scenarios::Scenario& preset : scenarios::Presets()) {
    *response->add_presets() = config::PresetToProto(preset);
  }
  return Answered(calls, grpc::Status::OK);
}

grpc::ServerUnaryReactor* ListModelsCall(const ServingState& serving,
                                         CallRegistry& calls,
                                         v1::ListModelsResponse* response) {
  if (serving.draining()) return Answered(calls, Unavailable());
  *response = config::DescribeModels();
  return Answered(calls, grpc::Status::OK);
}

grpc::ServerUnaryReactor* ListControllersCall(const ServingState& serving,
                                              CallRegistry& calls,
                                              const grpc::ByteBuffer& bytes,
                                              grpc::ByteBuffer* response) {
  v1::ListControllersRequest request;
  if (absl::Status s = config::ParseRequest(bytes, &request); !s.ok()) {
    return Answered(calls, ToGrpc(s));
  }
  if (serving.draining()) return Answered(calls, Unavailable());
  if (!request.preset().empty()) {
    auto preset = scenarios::FindPreset(request.preset());
    if (!preset.ok()) return Answered(calls, ToGrpc(preset.status()));
  }
  *response = Serialized(config::DescribeControllers(request.preset()));
  return Answered(calls, grpc::Status::OK);
}

}  // namespace armbench::server
