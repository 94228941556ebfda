#include "server/simulate_call.h"

#include <utility>
#include <vector>

#include "base/field_path.h"
#include "config/controller_proto.h"
#include "config/request_parsing.h"
#include "server/request_limits.h"
#include "server/run_stream.h"
#include "server/status.h"
#include "store/run_queries.h"

namespace armbench::server {

grpc::ServerWriteReactor<grpc::ByteBuffer>* StartSimulateCall(const CallDeps& deps,
                                                             grpc::CallbackServerContext* context,
                                                             const grpc::ByteBuffer& bytes) {
  const auto refuse = [&](grpc::Status status) { return FinishedStream(deps.calls, status); };
  if (deps.serving.draining()) return refuse(Unavailable());
  if (context->IsCancelled()) return refuse(grpc::Status(grpc::StatusCode::CANCELLED, "cancelled"));
  v1::SimulateRequest request;
  if (absl::Status s = config::ParseRequest(bytes, &request); !s.ok()) return refuse(ToGrpc(s));
  // Sizes before anything is resolved, costs before admission, admission before building.
  v1::SimulateRequest scratch;
  auto with_sets = WithSetsApplied(request, deps.limits, &scratch);
  if (!with_sets.ok()) return refuse(ToGrpc(with_sets.status()));
  const v1::SimulateRequest& r = **with_sets;
  auto run = config::ResolveScenario(r.preset(), r.scene(), r.faults(), r.reference(), r.options(),
                                     r.params(), r.bindings());
  if (!run.ok()) return refuse(ToGrpc(run.status()));
  const base::FieldPath controller = base::FieldPath().Field("controller");
  if (absl::Status s = config::ApplyController(r.controller(), controller, &run->scenario);
      !s.ok()) {
    return refuse(ToGrpc(s));
  }
  if (absl::Status s = CheckRunCost(run->scenario, deps.options); !s.ok()) return refuse(ToGrpc(s));
  if (absl::Status s = store::CheckRunContext(r.context(), base::FieldPath().Field("context"));
      !s.ok()) {
    return refuse(ToGrpc(s));
  }
  std::vector<PlannedRun> planned;
  planned.push_back({*std::move(run), "", controller, nullptr});
  planned.back().context = r.context();
  return StartRunStream<v1::SimulateResponse>(deps, context, std::move(planned),
                                              r.summary_only());
}

}  // namespace armbench::server
