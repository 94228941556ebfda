// Service: the handlers (validation, in the order of the work each check guards).

#include "server/service.h"

#include <set>
#include <utility>

#include "absl/cleanup/cleanup.h"
#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "config/controller_proto.h"
#include "config/overrides.h"
#include "config/request_parsing.h"
#include "config/urdf_models.h"
#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/method_handler.h"
#include "scenarios/presets.h"
#include "store/run_queries.h"

namespace armbench::server {

using base::Check;
using base::FieldPath;

namespace {

// The generated service's method indices (the order of `service ArmBench` in the proto).
constexpr int kListControllersMethod = 1;
constexpr int kSimulateMethod = 2;
constexpr int kCompareMethod = 3;
constexpr int kSweepMethod = 5;
constexpr int kStabilityMethod = 6;

}  // namespace

absl::StatusOr<std::unique_ptr<Service>> Service::Create(const ServerOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  auto pool = WorkerPool::Create(options.workers, options.max_queue);
  if (!pool.ok()) return pool.status();
  auto recorder = OpenRecorder(options);
  if (!recorder.ok()) return recorder.status();
  return std::unique_ptr<Service>(new Service(options, *std::move(pool), *std::move(recorder)));
}

Service::Service(const ServerOptions& options, std::unique_ptr<WorkerPool> pool,
                 std::unique_ptr<store::RunRecorder> recorder)
    : options_(options),
      limits_(RequestLimits::FromOptions(options)),
      recorder_(std::move(recorder)),
      pool_(std::move(pool)),
      connections_(RunsPerConnection(options)),
      calls_(options.stall_timeout, std::int64_t{options.max_free_heap_mb} << 20) {
  ParseRequestsHere();
}

Service::~Service() = default;

void Service::ParseRequestsHere() {
  using grpc::ByteBuffer;
  MarkMethodStreamed(
      kListControllersMethod,
      new grpc::internal::StreamedUnaryHandler<ByteBuffer, v1::ListControllersResponse>(
          [this](grpc::ServerContext* context,
                 grpc::ServerUnaryStreamer<ByteBuffer, v1::ListControllersResponse>* stream) {
            ByteBuffer bytes;
            v1::ListControllersRequest request;
            if (!stream->Read(&bytes)) return grpc::Status(grpc::StatusCode::CANCELLED, "no request");
            if (absl::Status s = config::ParseRequest(bytes, &request); !s.ok()) return ToGrpc(s);
            v1::ListControllersResponse response;
            grpc::Status status = ListControllers(context, &request, &response);
            if (status.ok()) stream->Write(response);
            return status;
          }));
  MarkMethodStreamed(
      kSimulateMethod,
      new grpc::internal::SplitServerStreamingHandler<ByteBuffer, v1::SimulateResponse>(
          [this](grpc::ServerContext* context,
                 grpc::ServerSplitStreamer<ByteBuffer, v1::SimulateResponse>* stream) {
            ByteBuffer bytes;
            v1::SimulateRequest request;
            if (!stream->Read(&bytes)) return grpc::Status(grpc::StatusCode::CANCELLED, "no request");
            if (absl::Status s = config::ParseRequest(bytes, &request); !s.ok()) return ToGrpc(s);
            bytes.Clear();
            return SimulateWith<v1::SimulateResponse>(context, request, stream);
          }));
  MarkMethodStreamed(
      kCompareMethod,
      new grpc::internal::SplitServerStreamingHandler<ByteBuffer, v1::CompareResponse>(
          [this](grpc::ServerContext* context,
                 grpc::ServerSplitStreamer<ByteBuffer, v1::CompareResponse>* stream) {
            ByteBuffer bytes;
            v1::CompareRequest request;
            if (!stream->Read(&bytes)) return grpc::Status(grpc::StatusCode::CANCELLED, "no request");
            if (absl::Status s = config::ParseRequest(bytes, &request); !s.ok()) return ToGrpc(s);
            bytes.Clear();
            return CompareWith<v1::CompareResponse>(context, request, stream);
          }));
  MarkMethodStreamed(
      kSweepMethod,
      new grpc::internal::SplitServerStreamingHandler<ByteBuffer, v1::SweepResponse>(
          [this](grpc::ServerContext* context,
                 grpc::ServerSplitStreamer<ByteBuffer, v1::SweepResponse>* stream) {
            ByteBuffer bytes;
            v1::SweepRequest request;
            if (!stream->Read(&bytes)) return grpc::Status(grpc::StatusCode::CANCELLED, "no request");
            if (absl::Status s = config::ParseRequest(bytes, &request); !s.ok()) return ToGrpc(s);
            bytes.Clear();
            return SweepWith(context, request, stream);
          }));
  MarkMethodStreamed(
      kStabilityMethod,
      new grpc::internal::StreamedUnaryHandler<ByteBuffer, v1::StabilityResponse>(
          [this](grpc::ServerContext* context,
                 grpc::ServerUnaryStreamer<ByteBuffer, v1::StabilityResponse>* stream) {
            ByteBuffer bytes;
            v1::StabilityRequest request;
            if (!stream->Read(&bytes)) return grpc::Status(grpc::StatusCode::CANCELLED, "no request");
            if (absl::Status s = config::ParseRequest(bytes, &request); !s.ok()) return ToGrpc(s);
            bytes.Clear();
            v1::StabilityResponse response;
            grpc::Status status = Stability(context, &request, &response);
            if (status.ok()) stream->Write(response);
            return status;
          }));
}

void Service::BeginDrain() { draining_ = true; }
void Service::CancelAll() { cancel_all_ = true; }

void Service::AbortAll() {
  cancel_all_ = true;
  calls_.AbortAll();
}

bool Service::WaitIdle(std::chrono::steady_clock::time_point deadline) const {
  if (!calls_.WaitEmpty(deadline)) return false;
  if (!pool_->WaitIdle(deadline)) return false;
  return connections_.WaitEmpty(deadline);
}

int Service::live_calls() const { return calls_.size(); }

grpc::Status Service::ListPresets(grpc::ServerContext*, const v1::ListPresetsRequest*,
                                  v1::ListPresetsResponse* response) {
  if (draining_) return Unavailable();
  for (const scenarios::Scenario& preset : scenarios::Presets()) {
    *response->add_presets() = config::PresetToProto(preset);
  }
  return grpc::Status::OK;
}

grpc::Status Service::ListModels(grpc::ServerContext*, const v1::ListModelsRequest*,
                                 v1::ListModelsResponse* response) {
  if (draining_) return Unavailable();
  *response = config::DescribeModels();
  return grpc::Status::OK;
}

grpc::Status Service::ListControllers(grpc::ServerContext*,
                                      const v1::ListControllersRequest* request,
                                      v1::ListControllersResponse* response) {
  if (draining_) return Unavailable();
  if (!request->preset().empty()) {
    auto preset = scenarios::FindPreset(request->preset());
    if (!preset.ok()) return ToGrpc(preset.status());
  }
  *response = config::DescribeControllers(request->preset());
  return grpc::Status::OK;
}

grpc::Status Service::Simulate(grpc::ServerContext* context, const v1::SimulateRequest* request,
                               grpc::ServerWriter<v1::SimulateResponse>* writer) {
  return SimulateWith<v1::SimulateResponse>(context, *request, writer);
}

grpc::Status Service::Compare(grpc::ServerContext* context, const v1::CompareRequest* request,
                              grpc::ServerWriter<v1::CompareResponse>* writer) {
  return CompareWith<v1::CompareResponse>(context, *request, writer);
}

template <class Response, class Writer>
grpc::Status Service::SimulateWith(grpc::ServerContext* context,
                                   const v1::SimulateRequest& request, Writer* writer) {
  const absl::Cleanup ended = [this] { calls_.NoteCallEnded(); };
  if (draining_) return Unavailable();
  if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
  // Sizes before anything is resolved, costs before admission, admission before building.
  v1::SimulateRequest scratch;
  auto with_sets = WithSetsApplied(request, limits_, &scratch);
  if (!with_sets.ok()) return ToGrpc(with_sets.status());
  const v1::SimulateRequest& r = **with_sets;
  auto run = config::ResolveScenario(r.preset(), r.scene(), r.faults(), r.reference(), r.options());
  if (!run.ok()) return ToGrpc(run.status());
  const FieldPath controller = FieldPath().Field("controller");
  if (absl::Status s = config::ApplyController(r.controller(), controller, &run->scenario);
      !s.ok()) {
    return ToGrpc(s);
  }
  if (absl::Status s = CheckRunCost(run->scenario, options_); !s.ok()) return ToGrpc(s);
  if (absl::Status s = store::CheckRunContext(r.context(), FieldPath().Field("context")); !s.ok()) {
    return ToGrpc(s);
  }
  std::vector<PlannedRun> planned;
  planned.push_back({*std::move(run), "", controller, nullptr});
  planned.back().context = r.context();
  return AdmitAndStream<Response>(context, writer, std::move(planned), r.summary_only());
}

template <class Response, class Writer>
grpc::Status Service::CompareWith(grpc::ServerContext* context, const v1::CompareRequest& request,
                                  Writer* writer) {
  const absl::Cleanup ended = [this] { calls_.NoteCallEnded(); };
  if (draining_) return Unavailable();
  if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
  v1::CompareRequest scratch;
  auto with_sets = WithSetsApplied(request, limits_, &scratch);
  if (!with_sets.ok()) return ToGrpc(with_sets.status());
  const v1::CompareRequest& r = **with_sets;
  if (r.runs_size() == 0) {
    return Error(grpc::StatusCode::INVALID_ARGUMENT, "runs: must have >= 1 run, got 0");
  }
  // A Compare's runs are admitted together: more than the pool ever admits is a limit of this
  // server (retrying cannot help), not "busy".
  if (const int most = pool_->workers() + pool_->max_queue(); r.runs_size() > most) {
    return Error(grpc::StatusCode::RESOURCE_EXHAUSTED,
                 absl::StrCat("runs: must have <= ", most, " runs on this server (server limit "
                              "--workers ", pool_->workers(), " + --max-queue ",
                              pool_->max_queue(), ": a Compare's runs are admitted together), got ",
                              r.runs_size()));
  }
  auto base =
      config::ResolveScenario(r.preset(), r.scene(), r.faults(), r.reference(), r.options());
  if (!base.ok()) return ToGrpc(base.status());
  if (absl::Status s = CheckRunCost(base->scenario, options_); !s.ok()) return ToGrpc(s);
  if (absl::Status s = store::CheckRunContext(r.context(), FieldPath().Field("context")); !s.ok()) {
    return ToGrpc(s);
  }
  std::vector<PlannedRun> planned;
  std::set<std::string> labels;
  for (int i = 0; i < r.runs_size(); ++i) {
    const v1::ComparedRun& compared = r.runs(i);
    const FieldPath run_path = FieldPath().Field("runs").Index(static_cast<std::size_t>(i));
    const FieldPath controller = run_path.Field("controller");
    if (!config::HasController(compared.controller())) {
      return ToGrpc(Check::Invalid(controller, "must select a controller"));
    }
    config::ResolvedRun run = *base;
    if (absl::Status s = config::ApplyController(compared.controller(), controller, &run.scenario);
        !s.ok()) {
      return ToGrpc(s);
    }
    std::string label =
        compared.label().empty() ? run.scenario.controller.name : compared.label();
    if (!labels.insert(label).second) {
      return Error(grpc::StatusCode::INVALID_ARGUMENT,
                   absl::StrCat(run_path.Field("label").str(), ": must be unique, got '", label,
                                "' twice"));
    }
    planned.push_back({std::move(run), std::move(label), controller, nullptr});
    planned.back().context = r.context();
  }
  return AdmitAndStream<Response>(context, writer, std::move(planned), r.summary_only());
}

}  // namespace armbench::server
