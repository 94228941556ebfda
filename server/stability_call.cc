#include "server/stability_call.h"

#include "server/overrides.h"

#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "base/field_path.h"
#include "sim/stability.h"
#include "server/service.h"
#include "server/translate.h"

namespace armbench::server {
namespace {

grpc::Status Invalid(std::string message) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, std::move(message));
}

// One study to run: the scenario of a controller and a bracket; the outcome lands in `out`.
struct StudyTask {
  scenes::Scenario scenario;
  sim::StabilityBracket bracket;
  sim::StabilityOutcome out;
};

v1::StabilityStudy StudyToProto(const StudyTask& task) {
  v1::StabilityStudy study;
  study.set_variable(task.bracket.variable == sim::StabilityVariable::kDt ? "dt"
                                                                          : "control_period");
  for (const sim::StabilityPoint& p : task.out.points) {
    v1::StabilityPoint* point = study.add_points();
    point->set_value(p.value);
    point->set_reason(EndReasonToProto(p.reason));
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

}  // namespace

grpc::Status RunStabilityCall(const v1::StabilityRequest& original, const ServerOptions& options,
                              WorkerPool& pool, const std::function<bool()>& cancelled,
                              v1::StabilityResponse* response) {
  v1::StabilityRequest request = original;
  if (absl::Status s = ApplySets(&request); !s.ok()) return ToGrpc(s);
  if (request.runs_size() == 0) return Invalid("runs: must have >= 1 run, got 0");
  if (request.runs_size() > options.max_compare_runs) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        absl::StrCat("runs: must have <= ", options.max_compare_runs,
                                     " runs (server limit), got ", request.runs_size()));
  }
  auto base = ResolveScenario(request.preset(), request.scene(), request.faults(),
                              request.reference(), request.options());
  if (!base.ok()) return ToGrpc(base.status());
  const scenes::RunOptions& o = base->scenario.options;
  if (std::isfinite(o.duration) && o.duration > options.max_duration) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        absl::StrCat("options.duration: must be <= ", options.max_duration,
                                     " s (server limit --max-duration), got ", o.duration));
  }

  sim::StabilityBracket dt;
  dt.variable = sim::StabilityVariable::kDt;
  dt.low = request.dt().has_low() ? request.dt().low() : 1e-5;
  dt.high = request.dt().has_high() ? request.dt().high() : 1e-3;
  sim::StabilityBracket period;
  period.variable = sim::StabilityVariable::kControlPeriod;
  period.low = request.control_period().has_low() ? request.control_period().low() : o.dt;
  period.high = request.control_period().has_high() ? request.control_period().high() : 100 * o.dt;
  for (sim::StabilityBracket* b : {&dt, &period}) {
    if (!request.metric().empty()) b->metric = request.metric();
    if (request.has_tolerance()) b->tolerance = request.tolerance();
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
  if (const double steps = o.duration / dt.low; steps > static_cast<double>(options.max_steps)) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        absl::StrCat("dt.low: duration / dt.low must be <= ", options.max_steps,
                                     " steps (server limit --max-steps), got ", steps));
  }

  std::vector<std::string> labels;
  std::vector<std::unique_ptr<StudyTask>> studies;  // per run: dt, then control period
  for (int i = 0; i < request.runs_size(); ++i) {
    const v1::ComparedRun& compared = request.runs(i);
    const std::string prefix = absl::StrCat("runs[", i, "].");
    const base::FieldPath controller =
        base::FieldPath().Field("runs").Index(static_cast<std::size_t>(i)).Field("controller");
    if (!HasController(compared.controller())) {
      return ToGrpc(base::Check::Invalid(controller, "must select a controller"));
    }
    ResolvedRun run = *base;
    if (absl::Status s = ApplyController(compared.controller(), controller, &run.scenario);
        !s.ok()) {
      return ToGrpc(s);
    }
    // The scenario as given must build (every field checked before any run starts).
    if (auto sim = sim::Simulation::Create(run.scenario, controller); !sim.ok()) {
      return ToGrpc(sim.status());
    }
    std::string label =
        compared.label().empty() ? run.scenario.controller.name : compared.label();
    for (const std::string& seen : labels) {
      if (seen == label) {
        return Invalid(absl::StrCat(prefix, "label: must be unique, got '", label, "' twice"));
      }
    }
    labels.push_back(label);
    studies.push_back(std::make_unique<StudyTask>(StudyTask{run.scenario, dt, {}}));
    if (!request.skip_control_period()) {
      studies.push_back(std::make_unique<StudyTask>(StudyTask{run.scenario, period, {}}));
    }
  }

  std::vector<WorkerPool::Task> tasks;
  for (const auto& study : studies) {
    StudyTask* t = study.get();
    tasks.push_back([t, &cancelled] { t->out = sim::RunStabilityStudy(t->scenario, t->bracket, cancelled); });
  }
  std::vector<std::uint64_t> ids;
  if (!pool.TrySubmit(std::move(tasks), &ids)) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        absl::StrCat("server busy: ", pool.pending(), " runs admitted (--workers ",
                                     pool.workers(), ", --max-queue ", pool.max_queue(),
                                     "); the study needs ", studies.size(), " workers' turns"));
  }
  pool.WaitDone(ids);
  if (cancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");

  response->set_metric(dt.metric);
  response->set_tolerance(dt.tolerance);
  const std::size_t per_run = request.skip_control_period() ? 1 : 2;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    v1::StabilityResult* result = response->add_results();
    result->set_label(labels[i]);
    *result->mutable_dt() = StudyToProto(*studies[i * per_run]);
    if (per_run == 2) *result->mutable_control_period() = StudyToProto(*studies[i * per_run + 1]);
  }
  return grpc::Status::OK;
}

}  // namespace armbench::server
