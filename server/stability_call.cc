#include "server/stability_call.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/cleanup/cleanup.h"
#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "base/field_path.h"
#include "config/translate.h"
#include "config/request_parsing.h"
#include "sim/stability.h"
#include "server/run_stream.h"
#include "server/service_call.h"

namespace armbench::server {
namespace {

grpc::Status Invalid(std::string message) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, std::move(message));
}

// One study to run: the scenario of a controller and a bracket; the outcome lands in `out`.
struct StudyTask {
  scenarios::Scenario scenario;
  sim::StabilityBracket bracket;
  std::string name;  // "proposed_known dt", for logs and failures
  sim::StabilityOutcome out;
  absl::Status failure;  // a throw inside the study (Contained); OK when none
};

v1::StabilityStudy StudyToProto(const StudyTask& task) {
  v1::StabilityStudy study;
  study.set_variable(task.bracket.variable == sim::StabilityVariable::kDt ? "dt"
                                                                          : "control_period");
  for (const sim::StabilityPoint& p : task.out.points) {
    v1::StabilityPoint* point = study.add_points();
    point->set_value(p.value);
    point->set_reason(config::EndReasonToProto(p.reason));
    if (p.metric.has_value()) point->set_metric(*p.metric);
    point->set_passes(p.passes);
    if (p.reason == sim::EndReason::kDiverged) {
      point->set_cause(std::string(sim::DivergenceCauseName(p.cause)));
    }
    point->set_end_time(p.end_time);
  }
  if (task.out.reference_metric) study.set_reference_metric(*task.out.reference_metric);
  if (task.out.largest_passing) study.set_largest_passing(*task.out.largest_passing);
  if (task.out.smallest_failing) study.set_smallest_failing(*task.out.smallest_failing);
  study.set_note(task.out.note);
  return study;
}

// The call: Start() validates and submits the studies; the last one to end answers.
class StabilityCall final : public grpc::ServerUnaryReactor {
 public:
  StabilityCall(const CallDeps& deps, grpc::CallbackServerContext* context,
                grpc::ByteBuffer* response)
      : deps_(deps), context_(context), response_(response) {}

  void Start(const grpc::ByteBuffer& bytes) {
    if (grpc::Status refused = Submit(bytes); !refused.ok()) {
      hold_.reset();
      return Finish(refused);
    }
  }

  void OnCancel() override {
    // The studies not started never will (a running one ends at its next poll).
    StudiesEnded(deps_.pool.Withdraw(ids_));
  }

  void OnDone() override {
    deps_.calls.NoteCallEnded();
    delete this;
  }

 private:
  grpc::Status Submit(const grpc::ByteBuffer& bytes);
  // `n` studies ended or were withdrawn; the call that counts the last one answers. Nothing
  // touches the reactor after that (OnDone may delete it at once).
  void StudiesEnded(int n) {
    if (n == 0 || remaining_.fetch_sub(n) != n) return;
    hold_.reset();
    Finish(Answer());
  }
  grpc::Status Answer();

  const CallDeps& deps_;
  grpc::CallbackServerContext* const context_;
  grpc::ByteBuffer* const response_;
  std::optional<ConnectionQuota::Hold> hold_;
  // Per run: dt, then control period. Owned jointly with the tasks.
  std::shared_ptr<std::vector<std::unique_ptr<StudyTask>>> studies_ =
      std::make_shared<std::vector<std::unique_ptr<StudyTask>>>();
  std::vector<std::string> labels_;
  std::size_t per_run_{2};
  sim::StabilityBracket dt_;
  std::vector<std::uint64_t> ids_;  // set once, before any reaction
  std::atomic<int> remaining_{0};   // studies neither ended nor withdrawn
};

grpc::Status StabilityCall::Submit(const grpc::ByteBuffer& bytes) {
  if (deps_.serving.draining()) return Unavailable();
  v1::StabilityRequest original;
  if (absl::Status s = config::ParseRequest(bytes, &original); !s.ok()) return ToGrpc(s);
  const ServerOptions& options = deps_.options;
  const RequestLimits& limits = deps_.limits;
  WorkerPool& pool = deps_.pool;
  ConnectionQuota& connections = deps_.connections;
  const std::string connection = context_->peer();
  const ServingState& serving = deps_.serving;
  grpc::CallbackServerContext* const context = context_;
  const std::function<bool()> cancelled = [&serving, context] {
    return serving.cancel_all() || context->IsCancelled();
  };
  // Sizes (runs, set entries, texts) before anything is parsed or resolved.
  v1::StabilityRequest scratch;
  auto with_sets = WithSetsApplied(original, limits, &scratch);
  if (!with_sets.ok()) return ToGrpc(with_sets.status());
  const v1::StabilityRequest& request = **with_sets;
  if (request.runs_size() == 0) return Invalid("runs: must have >= 1 run, got 0");
  auto base = config::ResolveScenario(request.preset(), request.scene(), request.faults(),
                                      request.reference(), request.options());
  if (!base.ok()) return ToGrpc(base.status());
  if (absl::Status s = CheckRunCost(base->scenario, options); !s.ok()) return ToGrpc(s);
  const scenarios::RunOptions& o = base->scenario.options;

  sim::StabilityBracket dt;
  dt.variable = sim::StabilityVariable::kDt;
  dt.low = request.dt().has_low() ? request.dt().low() : 1e-5;
  dt.high = request.dt().has_high() ? request.dt().high() : 1e-3;
  sim::StabilityBracket period;
  period.variable = sim::StabilityVariable::kControlPeriod;
  period.low = request.control_period().has_low() ? request.control_period().low() : o.dt;
  period.high = request.control_period().has_high() ? request.control_period().high() : 100 * o.dt;
  if (request.has_tolerance() && request.has_relative_tolerance()) {
    return Invalid("relative_tolerance: give tolerance (absolute) or relative_tolerance, not both");
  }
  for (sim::StabilityBracket* b : {&dt, &period}) {
    if (!request.metric().empty()) b->metric = request.metric();
    if (request.has_tolerance()) {
      b->tolerance = request.tolerance();
      b->relative_tolerance = false;
    }
    if (request.has_relative_tolerance()) b->tolerance = request.relative_tolerance();
    if (request.has_resolution()) b->resolution = request.resolution();
  }
  if (absl::Status s = sim::ValidateBracket(dt, base->scenario, "dt."); !s.ok()) return ToGrpc(s);
  if (!request.skip_control_period()) {
    if (absl::Status s = sim::ValidateBracket(period, base->scenario, "control_period.");
        !s.ok()) {
      return ToGrpc(s);
    }
  }
  // The largest run of the dt study is its reference at dt.low.
  if (const double steps = o.duration / dt.low; !(steps <= static_cast<double>(options.max_steps))) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        absl::StrCat("dt.low: duration / dt.low must be <= ", options.max_steps,
                                     " steps (server limit --max-steps), got ",
                                     base::Shortest(steps)));
  }

  std::vector<std::string>& labels = labels_;
  std::vector<base::FieldPath> controller_paths;
  const auto& studies = studies_;
  for (int i = 0; i < request.runs_size(); ++i) {
    const v1::ComparedRun& compared = request.runs(i);
    const std::string prefix = absl::StrCat("runs[", i, "].");
    const base::FieldPath controller =
        base::FieldPath().Field("runs").Index(static_cast<std::size_t>(i)).Field("controller");
    if (!config::HasController(compared.controller())) {
      return ToGrpc(base::Check::Invalid(controller, "must select a controller"));
    }
    config::ResolvedRun run = *base;
    if (absl::Status s = config::ApplyController(compared.controller(), controller, &run.scenario);
        !s.ok()) {
      return ToGrpc(s);
    }
    std::string label =
        compared.label().empty() ? run.scenario.controller.name : compared.label();
    for (const std::string& seen : labels) {
      if (seen == label) {
        return Invalid(absl::StrCat(prefix, "label: must be unique, got '", label, "' twice"));
      }
    }
    labels.push_back(label);
    controller_paths.push_back(controller);
    studies->push_back(std::make_unique<StudyTask>(
        StudyTask{run.scenario, dt, absl::StrCat(label, " dt"), {}, {}}));
    if (!request.skip_control_period()) {
      studies->push_back(std::make_unique<StudyTask>(
          StudyTask{run.scenario, period, absl::StrCat(label, " control_period"), {}, {}}));
    }
  }

  // Admission before any simulation is built: a window of at most --workers slots, through
  // which every study runs in turn (WorkerPool::Admission::SubmitThrough), so a study of any
  // size runs on any server, and a worker freed between two of its studies goes to whoever
  // queued first. Refused only when the window does not fit now (retrying helps then).
  const int window = std::min(static_cast<int>(studies->size()), pool.workers());
  auto held = connections.TryTake(connection, window);
  if (!held) return BusyConnection(connections, connection, pool, window);
  hold_.emplace(*std::move(held));
  auto admission = pool.TryAdmit(window);
  if (!admission) {
    return Busy(pool, absl::StrCat("the study needs ", window, " at a time (", studies->size(),
                                   " studies in turn)"));
  }
  // The scenario as given must build (every field checked before any run starts); one at a
  // time, dropped at once.
  per_run_ = request.skip_control_period() ? 1 : 2;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (auto sim = sim::Simulation::Create((*studies)[i * per_run_]->scenario,
                                           controller_paths[i], cancelled);
        !sim.ok()) {
      if (absl::IsCancelled(sim.status()) && serving.cancel_all()) return Unavailable();
      return ToGrpc(sim.status());
    }
  }
  dt_ = dt;

  std::vector<WorkerPool::Task> tasks;
  for (std::size_t k = 0; k < studies->size(); ++k) {
    tasks.push_back([studies = studies_, k, cancelled, hook = &deps_.run_hook] {
      StudyTask& t = *(*studies)[k];
      if (cancelled()) return;  // its turn came after the call ended: nothing to run
      t.failure = Contained(t.name, [&] {
        if (*hook) (*hook)(t.name);
        t.out = sim::RunStabilityStudy(t.scenario, t.bracket, cancelled);
      });
    });
  }
  remaining_ = static_cast<int>(tasks.size());
  // Each study's end, once its worker is counted free: the call answers after the last.
  admission->SubmitThrough(std::move(tasks), &ids_, [this] { StudiesEnded(1); });
  return grpc::Status::OK;
}

grpc::Status StabilityCall::Answer() {
  for (const auto& study : *studies_) {
    if (!study->failure.ok()) return ToGrpc(study->failure);
  }
  if (deps_.serving.cancel_all() || context_->IsCancelled()) {
    if (deps_.serving.cancel_all()) return Unavailable();
    return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
  }
  v1::StabilityResponse response;
  response.set_metric(dt_.metric);
  response.set_tolerance(dt_.tolerance);
  response.set_relative_tolerance(dt_.relative_tolerance);
  for (const auto& study : *studies_) {
    if (!study->out.metric_unit.empty()) response.set_metric_unit(study->out.metric_unit);
  }
  for (std::size_t i = 0; i < labels_.size(); ++i) {
    v1::StabilityResult* result = response.add_results();
    result->set_label(labels_[i]);
    *result->mutable_dt() = StudyToProto(*(*studies_)[i * per_run_]);
    if (per_run_ == 2) {
      *result->mutable_control_period() = StudyToProto(*(*studies_)[i * per_run_ + 1]);
    }
  }
  *response_ = Serialized(response);
  return grpc::Status::OK;
}

}  // namespace

grpc::ServerUnaryReactor* StartStabilityCall(const CallDeps& deps,
                                             grpc::CallbackServerContext* context,
                                             const grpc::ByteBuffer& request,
                                             grpc::ByteBuffer* response) {
  auto* call = new StabilityCall(deps, context, response);
  call->Start(request);
  return call;
}

}  // namespace armbench::server
