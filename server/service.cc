#include "server/service.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <type_traits>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/check.h"
#include "scenes/presets.h"
#include "server/chunk_sink.h"
#include "server/service_call.h"
#include "server/stability_call.h"
#include "server/overrides.h"
#include "server/stream_queue.h"
#include "server/urdf_models.h"
#include "sim/simulation.h"
#include "spdlog/spdlog.h"

#ifndef ARMBENCH_VERSION
#define ARMBENCH_VERSION "unknown"
#endif

namespace armbench::server {

using base::Check;
using base::FieldPath;

namespace {

// A status with the message capped (what the call sends must fit in gRPC's header limit).
grpc::Status Error(grpc::StatusCode code, std::string message) {
  return grpc::Status(code, CappedMessage(std::move(message)));
}

// Sample bytes that may wait per run between its worker and the stream's writer: enough chunks
// to ride out the writer being descheduled for a few milliseconds without stalling the
// simulation, few enough that a slow reader costs a bounded 2 MiB per run.
constexpr std::int64_t kQueuedBytesPerRun = 2 << 20;
constexpr std::int64_t kMinQueuedPerRun = 2, kMaxQueuedPerRun = 16;

// A response of the call's type, tagged with the run's label when the type has one.
template <class Response>
Response Tagged(const std::string& label) {
  Response r;
  if constexpr (std::is_same_v<Response, v1::CompareResponse>) r.set_label(label);
  return r;
}

std::string_view SceneName(const scenes::Scenario& s) {
  return s.name.empty() ? std::string_view("(inline)") : std::string_view(s.name);
}

}  // namespace

std::string ServerVersion() { return absl::StrCat("armbench ", ARMBENCH_VERSION); }

std::string CappedMessage(std::string message) {
  static constexpr std::string_view kEllipsis = "…";
  if (message.size() <= kMaxStatusMessageBytes) return message;
  std::size_t end = kMaxStatusMessageBytes - kEllipsis.size();
  while (end > 0 && (static_cast<unsigned char>(message[end]) & 0xC0) == 0x80) --end;
  message.resize(end);
  message += kEllipsis;
  return message;
}

// absl and gRPC share the canonical status codes, number for number.
grpc::Status ToGrpc(const absl::Status& s) {
  return Error(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()));
}

Service::Service(const ServerOptions& options)
    : options_(options), pool_(options.workers, options.max_queue) {
  if (options_.stall_timeout > 0) {
    watcher_ = std::jthread([this](std::stop_token stop) { Watch(stop); });
  }
}

Service::~Service() = default;

void Service::BeginDrain() { draining_ = true; }
void Service::CancelAll() { cancel_all_ = true; }

void Service::AbortAll() {
  cancel_all_ = true;
  std::lock_guard lock(calls_mu_);
  abort_all_ = true;
  for (Call* call : calls_) {
    call->aborted = true;
    call->Cancel();
  }
}

bool Service::WaitIdle(std::chrono::steady_clock::time_point deadline) const {
  {
    std::unique_lock lock(calls_mu_);
    if (!calls_cv_.wait_until(lock, deadline, [this] { return calls_.empty(); })) return false;
  }
  return pool_.WaitIdle(deadline);
}

int Service::live_calls() const {
  std::lock_guard lock(calls_mu_);
  return static_cast<int>(calls_.size());
}

// The stall watchdog: a call whose write has been in flight for --stall-timeout (its client
// stopped reading, and HTTP/2 flow control holds the write) is cancelled, which frees its
// worker; otherwise such a client would hold a worker for as long as it keeps the call open.
void Service::Watch(std::stop_token stop) {
  // (Capped at 30 years: nanoseconds in an int64 reach 292.)
  const auto timeout = std::chrono::duration<double>(std::min(options_.stall_timeout, 1e9));
  const std::int64_t timeout_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
  // Checked a few times per timeout: a stall is caught at most a quarter late.
  const auto period = std::clamp<std::chrono::steady_clock::duration>(
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(timeout / 4),
      std::chrono::milliseconds(10), std::chrono::seconds(1));
  std::unique_lock lock(calls_mu_);
  while (!stop.stop_requested()) {
    calls_cv_.wait_for(lock, stop, period, [] { return false; });
    const std::int64_t now = NowNs();
    for (Call* call : calls_) {
      const std::int64_t since = call->write_since.load();
      if (since == 0 || now - since < timeout_ns || call->stalled) continue;
      call->stalled = true;
      spdlog::warn("call of run(s) {} stalled: its client accepted no write for {} s "
                   "(--stall-timeout); cancelling it",
                   call->runs, options_.stall_timeout);
      call->Cancel();
    }
  }
}

grpc::Status Service::ListPresets(grpc::ServerContext*, const v1::ListPresetsRequest*,
                                  v1::ListPresetsResponse* response) {
  if (draining_) return Unavailable();
  for (const scenes::Scenario& preset : scenes::Presets()) {
    *response->add_presets() = PresetToProto(preset);
  }
  return grpc::Status::OK;
}

grpc::Status Service::ListModels(grpc::ServerContext*, const v1::ListModelsRequest*,
                                 v1::ListModelsResponse* response) {
  if (draining_) return Unavailable();
  *response = DescribeModels();
  return grpc::Status::OK;
}

grpc::Status Service::ListControllers(grpc::ServerContext*,
                                      const v1::ListControllersRequest* request,
                                      v1::ListControllersResponse* response) {
  if (draining_) return Unavailable();
  if (!request->preset().empty()) {
    auto preset = scenes::FindPreset(request->preset());
    if (!preset.ok()) return ToGrpc(preset.status());
  }
  *response = DescribeControllers(request->preset());
  return grpc::Status::OK;
}

absl::StatusOr<Service::Job> Service::MakeJob(
    ResolvedRun run, std::string label, const base::FieldPath& controller_path,
    std::unique_ptr<controllers::Controller> controller) {
  const scenes::Scenario& s = run.scenario;
  const scenes::RunOptions& o = s.options;
  const auto links = static_cast<int>(s.scene.arm.links.size());
  if (s.scene.kind == scenes::SceneKind::kArm && links > options_.max_joints) {
    return absl::ResourceExhaustedError(absl::StrCat("scene.arm.links: must have <= ",
                                                     options_.max_joints,
                                                     " links (server limit), got ", links));
  }
  if (std::isfinite(o.duration) && o.duration > options_.max_duration) {
    return absl::ResourceExhaustedError(
        absl::StrCat("options.duration: must be <= ", options_.max_duration,
                     " s (server limit --max-duration), got ", o.duration));
  }
  const double steps = o.duration / o.dt;
  if (std::isfinite(steps) && o.dt > 0 && steps > static_cast<double>(options_.max_steps)) {
    return absl::ResourceExhaustedError(
        absl::StrCat("options.dt: duration / dt must be <= ", options_.max_steps,
                     " steps (server limit --max-steps), got ", steps));
  }
  auto sim = controller ? sim::Simulation::Create(s, std::move(controller))
                        : sim::Simulation::Create(s, controller_path);
  if (!sim.ok()) return sim.status();
  Job job;
  job.run_id = absl::StrFormat("r%06d", next_run_++);
  job.label = std::move(label);
  job.sim = *std::move(sim);
  const int m = job.sim->dof();
  const std::int64_t bytes_per_sample = ChunkSink::ChunkBytes(m, 1);
  job.chunk_samples = static_cast<int>(std::clamp<std::int64_t>(
      options_.max_chunk_bytes / bytes_per_sample, 1, run.chunk_samples));
  v1::RunHeader& h = job.header;
  h.set_run_id(job.run_id);
  *h.mutable_scenario() = ScenarioToProto(s, job.chunk_samples);
  for (const sim::SignalInfo& signal : sim::Signals(m)) {
    v1::SignalInfo* info = h.add_signals();
    info->set_name(std::string(signal.name));
    info->set_width(signal.width);
  }
  h.set_server_version(ServerVersion());
  h.set_dof(m);
  h.set_total_steps(job.sim->total_steps());
  h.set_expected_samples(job.sim->expected_samples());
  h.set_chunk_samples(job.chunk_samples);
  for (const std::string& warning : job.sim->warnings()) h.add_warnings(warning);
  return job;
}

// Why a run was cancelled, for its summary and the log line (a client's own cancel needs no
// explanation).
std::string Service::CancelDetail(const Call& call) const {
  if (call.stalled) {
    return absl::StrCat("the client accepted no write for ", options_.stall_timeout,
                        " s (--stall-timeout)");
  }
  if (call.aborted) {
    return "the server is shutting down; the stream did not end after its grace period";
  }
  if (cancel_all_) return "the server is shutting down (--grace-period over)";
  return "";
}

template <class Response, class Queue>
void Service::RunJob(Job& job, Queue& queue, const Call& call,
                     const std::function<bool()>& cancelled, bool summary_only) {
  const scenes::Scenario& s = job.sim->scenario();
  spdlog::info("run {} start: preset={} controller={}{} steps={} dt={} samples={}", job.run_id,
               SceneName(s), s.controller.name,
               job.label.empty() ? "" : absl::StrCat(" label=", job.label), job.sim->total_steps(),
               s.options.dt, summary_only ? 0 : job.sim->expected_samples());
  sim::RunResult result;
  if (cancelled()) {
    result.reason = sim::EndReason::kCancelled;  // cancelled while it waited in the queue
  } else {
    ChunkSink sink(
        job.sim->dof(), job.chunk_samples,
        [&](v1::SampleChunk chunk) {
          Response r = Tagged<Response>(job.label);
          *r.mutable_chunk() = std::move(chunk);
          return queue.Push(std::move(r), [&call] { return call.context->IsCancelled(); });
        },
        cancelled);
    result = job.sim->Run(summary_only ? nullptr : &sink, cancelled, kPollSteps);
    if (!summary_only && result.reason != sim::EndReason::kCancelled) sink.Flush();
  }
  if (result.reason == sim::EndReason::kCancelled && result.detail.empty()) {
    result.detail = CancelDetail(call);
  }
  Response r = Tagged<Response>(job.label);
  *r.mutable_summary() = SummaryToProto(result);
  queue.Push(std::move(r), [&call] { return call.context->IsCancelled(); });
  spdlog::info("run {} end: preset={} controller={} reason={} steps={} samples={} wall={:.3f}s{}",
               job.run_id, SceneName(s), s.controller.name,
               sim::EndReasonName(result.reason), result.steps, result.samples,
               result.wall_time_s,
               result.detail.empty() ? "" : absl::StrCat(" (", result.detail, ")"));
}

template <class Response>
grpc::Status Service::Stream(grpc::ServerContext* context, grpc::ServerWriter<Response>* writer,
                             std::vector<Job>& jobs, bool summary_only) {
  std::int64_t capacity = 0;
  for (const Job& job : jobs) {
    const std::int64_t bytes = ChunkSink::ChunkBytes(job.sim->dof(), job.chunk_samples);
    capacity += std::clamp(kQueuedBytesPerRun / bytes, kMinQueuedPerRun, kMaxQueuedPerRun);
  }
  StreamQueue<Response> queue(static_cast<std::size_t>(capacity), static_cast<int>(jobs.size()));
  Call call{context, [&queue] { queue.Close(); }, {}};
  for (const Job& job : jobs) absl::StrAppend(&call.runs, call.runs.empty() ? "" : ",", job.run_id);
  const Registration registration(*this, call);
  const std::function<bool()> cancelled = [&] {
    return cancel_all_.load() || queue.closed() || context->IsCancelled();
  };
  std::vector<WorkerPool::Task> tasks;
  for (Job& job : jobs) {
    tasks.push_back([this, &job, &queue, &call, &cancelled, summary_only] {
      RunJob<Response>(job, queue, call, cancelled, summary_only);
      queue.ProducerDone();
    });
  }
  std::vector<std::uint64_t> ids;
  if (!pool_.TrySubmit(std::move(tasks), &ids)) {
    return Error(grpc::StatusCode::RESOURCE_EXHAUSTED,
                 absl::StrCat("server busy: ", pool_.pending(), " runs admitted (--workers ",
                              pool_.workers(), ", --max-queue ", pool_.max_queue(),
                              "); this call needs ", jobs.size(), ", retry later"));
  }
  // The handler is the stream's only writer: headers first, then what the runs queue. A write
  // in flight is timed for the stall watchdog; a cancelled call's write returns false.
  const auto write = [&](const Response& r) {
    call.write_since = NowNs();
    const bool ok = writer->Write(r);
    call.write_since = 0;
    return ok;
  };
  bool open = true;
  for (Job& job : jobs) {
    Response r = Tagged<Response>(job.label);
    *r.mutable_header() = std::move(job.header);
    open = open && write(r);
  }
  if (!open) queue.Close();
  Response message;
  while (true) {
    const auto got = queue.Pop(&message, std::chrono::milliseconds(50));
    if (got == StreamQueue<Response>::PopResult::kFinished) break;
    if (got == StreamQueue<Response>::PopResult::kMessage) {
      if (!write(message)) queue.Close();
      continue;
    }
    if (queue.closed() || context->IsCancelled()) {
      // The runs that have not started will not: take them back so the call can end now.
      queue.Close();
      queue.ProducerDone(pool_.Withdraw(ids));
    }
  }
  // Every run has pushed its last message; return only once their workers are free again, so
  // a call that has ended never still counts against admission.
  pool_.WaitDone(ids);
  if (call.stalled) {
    return Error(grpc::StatusCode::CANCELLED,
                 absl::StrCat("cancelled: the client accepted no write for ",
                              options_.stall_timeout, " s (--stall-timeout)"));
  }
  if (call.aborted) return Unavailable();
  if (context->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
  if (cancel_all_) return Unavailable();
  return grpc::Status::OK;
}

grpc::Status Service::Simulate(grpc::ServerContext* context, const v1::SimulateRequest* request,
                               grpc::ServerWriter<v1::SimulateResponse>* writer) {
  if (draining_) return Unavailable();
  v1::SimulateRequest with_sets;
  if (request->set_size() > 0) {
    with_sets = *request;
    if (absl::Status s = ApplySets(&with_sets); !s.ok()) return ToGrpc(s);
    request = &with_sets;
  }
  auto run = ResolveScenario(request->preset(), request->scene(), request->faults(),
                             request->reference(), request->options());
  if (!run.ok()) return ToGrpc(run.status());
  const FieldPath controller = FieldPath().Field("controller");
  if (absl::Status s = ApplyController(request->controller(), controller, &run->scenario);
      !s.ok()) {
    return ToGrpc(s);
  }
  auto job = MakeJob(*std::move(run), "", controller);
  if (!job.ok()) return ToGrpc(job.status());
  std::vector<Job> jobs;
  jobs.push_back(*std::move(job));
  return Stream(context, writer, jobs, request->summary_only());
}

grpc::Status Service::Compare(grpc::ServerContext* context, const v1::CompareRequest* request,
                              grpc::ServerWriter<v1::CompareResponse>* writer) {
  if (draining_) return Unavailable();
  v1::CompareRequest with_sets;
  if (request->set_size() > 0) {
    with_sets = *request;
    if (absl::Status s = ApplySets(&with_sets); !s.ok()) return ToGrpc(s);
    request = &with_sets;
  }
  if (request->runs_size() == 0) {
    return Error(grpc::StatusCode::INVALID_ARGUMENT, "runs: must have >= 1 run, got 0");
  }
  if (request->runs_size() > options_.max_compare_runs) {
    return Error(grpc::StatusCode::RESOURCE_EXHAUSTED,
                 absl::StrCat("runs: must have <= ", options_.max_compare_runs,
                              " runs (server limit), got ", request->runs_size()));
  }
  auto base = ResolveScenario(request->preset(), request->scene(), request->faults(),
                              request->reference(), request->options());
  if (!base.ok()) return ToGrpc(base.status());
  std::vector<Job> jobs;
  std::set<std::string> labels;
  for (int i = 0; i < request->runs_size(); ++i) {
    const v1::ComparedRun& compared = request->runs(i);
    const FieldPath run_path = FieldPath().Field("runs").Index(static_cast<std::size_t>(i));
    const FieldPath controller = run_path.Field("controller");
    if (!HasController(compared.controller())) {
      return ToGrpc(Check::Invalid(controller, "must select a controller"));
    }
    ResolvedRun run = *base;
    if (absl::Status s = ApplyController(compared.controller(), controller, &run.scenario);
        !s.ok()) {
      return ToGrpc(s);
    }
    std::string label =
        compared.label().empty() ? run.scenario.controller.name : compared.label();
    auto job = MakeJob(std::move(run), label, controller);
    if (!job.ok()) return ToGrpc(job.status());
    if (!labels.insert(label).second) {
      return Error(grpc::StatusCode::INVALID_ARGUMENT,
                   absl::StrCat(run_path.Field("label").str(), ": must be unique, got '", label,
                                "' twice"));
    }
    jobs.push_back(*std::move(job));
  }
  return Stream(context, writer, jobs, request->summary_only());
}

// The step-size study (server/stability_call.h): its studies run on the same pool as the streams.
grpc::Status Service::Stability(grpc::ServerContext* context, const v1::StabilityRequest* request,
                                v1::StabilityResponse* response) {
  if (draining_) return Unavailable();
  const std::function<bool()> cancelled = [this, context] {
    return cancel_all_.load() || context->IsCancelled();
  };
  return RunStabilityCall(*request, options_, pool_, cancelled, response);
}

}  // namespace armbench::server
