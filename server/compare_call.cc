#include "server/compare_call.h"

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "base/field_path.h"
#include "config/controller_proto.h"
#include "config/request_parsing.h"
#include "server/request_limits.h"
#include "server/run_stream.h"
#include "server/status.h"
#include "store/run_queries.h"

namespace armbench::server {

using base::FieldPath;

grpc::ServerWriteReactor<grpc::ByteBuffer>* StartCompareCall(const CallDeps& deps,
                                                            grpc::CallbackServerContext* context,
                                                            const grpc::ByteBuffer& bytes) {
  const auto refuse = [&](grpc::Status status) { return FinishedStream(deps.calls, status); };
  if (deps.serving.draining()) return refuse(Unavailable());
  if (context->IsCancelled()) return refuse(grpc::Status(grpc::StatusCode::CANCELLED, "cancelled"));
  v1::CompareRequest request;
  if (absl::Status s = config::ParseRequest(bytes, &request); !s.ok()) return refuse(ToGrpc(s));
  v1::CompareRequest scratch;
  auto with_sets = WithSetsApplied(request, deps.limits, &scratch);
  if (!with_sets.ok()) return refuse(ToGrpc(with_sets.status()));
  const v1::CompareRequest& r = **with_sets;
  if (r.runs_size() == 0) {
    return refuse(Error(grpc::StatusCode::INVALID_ARGUMENT, "runs: must have >= 1 run, got 0"));
  }
  // A Compare's runs are admitted together: more than the pool ever admits is a limit of this
  // server (retrying cannot help), not "busy".
  const WorkerPool& pool = deps.pool;
  if (const int most = pool.workers() + pool.max_queue(); r.runs_size() > most) {
    return refuse(Error(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        absl::StrCat("runs: must have <= ", most, " runs on this server (server limit --workers ",
                     pool.workers(), " + --max-queue ", pool.max_queue(),
                     ": a Compare's runs are admitted together), got ", r.runs_size())));
  }
  auto base = config::ResolveScenario(r.preset(), r.scene(), r.faults(), r.reference(),
                                      r.options(), r.params(), r.bindings());
  if (!base.ok()) return refuse(ToGrpc(base.status()));
  if (absl::Status s = CheckRunCost(base->scenario, deps.options); !s.ok()) {
    return refuse(ToGrpc(s));
  }
  if (absl::Status s = store::CheckRunContext(r.context(), FieldPath().Field("context")); !s.ok()) {
    return refuse(ToGrpc(s));
  }
  std::vector<PlannedRun> planned;
  std::set<std::string> labels;
  for (int i = 0; i < r.runs_size(); ++i) {
    const v1::ComparedRun& compared = r.runs(i);
    const FieldPath run_path = FieldPath().Field("runs").Index(static_cast<std::size_t>(i));
    const FieldPath controller = run_path.Field("controller");
    if (!config::HasController(compared.controller())) {
      return refuse(ToGrpc(base::Check::Invalid(controller, "must select a controller")));
    }
    config::ResolvedRun run = *base;
    if (absl::Status s = config::ApplyController(compared.controller(), controller, &run.scenario);
        !s.ok()) {
      return refuse(ToGrpc(s));
    }
    std::string label =
        compared.label().empty() ? run.scenario.controller.name : compared.label();
    if (!labels.insert(label).second) {
      return refuse(Error(grpc::StatusCode::INVALID_ARGUMENT,
                          absl::StrCat(run_path.Field("label").str(), ": must be unique, got '",
                                       label, "' twice")));
    }
    planned.push_back({std::move(run), std::move(label), controller, nullptr});
    planned.back().context = r.context();
  }
  return StartRunStream<v1::CompareResponse>(deps, context, std::move(planned), r.summary_only());
}

}  // namespace armbench::server
