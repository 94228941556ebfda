#include "sim/simulation.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "base/check.h"
#include "controllers/registry.h"
#include "scenes/expression.h"
#include "scenes/fault_chains.h"
#include "scenes/fault_kinds.h"
#include "scenes/fault_model.h"
#include "scenes/plant_factory.h"
#include "scenes/reference.h"
#include "scenes/urdf_arm.h"

namespace armbench::sim {
namespace {

using base::Check;
using base::FieldPath;
using Eigen::VectorXd;

// The most steps (duration / dt, control_period / dt) a run can count: beyond 2^53 a double no
// longer tells consecutive integers apart (and the int64 conversion would soon overflow). A
// server bounds runs far lower (its --max-steps) before it builds one.
constexpr double kMaxCountableSteps = 9007199254740992.0;  // 2^53

absl::Status ValidateOptions(const scenarios::RunOptions& o, const FieldPath& path) {
  if (absl::Status s = Check::Positive(path.Field("dt"), o.dt); !s.ok()) return s;
  if (absl::Status s = Check::Positive(path.Field("duration"), o.duration); !s.ok()) return s;
  if (const double steps = o.duration / o.dt;
      std::abs(steps - std::round(steps)) > 1e-9 * steps || std::round(steps) < 1) {
    return Check::Violated(path.Field("duration"),
                           absl::StrCat("a multiple of dt = ", base::Shortest(o.dt)), o.duration);
  }
  if (!(o.duration / o.dt <= kMaxCountableSteps)) {
    return Check::Violated(path.Field("dt"),
                           "such that duration / dt <= 2^53 = 9007199254740992 steps",
                           o.duration / o.dt);
  }
  // 0 means "dt".
  if (absl::Status s = Check::NonNegative(path.Field("control_period"), o.control_period);
      !s.ok()) {
    return s;
  }
  if (o.control_period > 0) {
    const double ratio = o.control_period / o.dt;
    // Before any conversion to an integer: beyond int64 the cast is undefined (it behaved as
    // control_period = dt while the header reported the value asked for).
    if (!(ratio <= kMaxCountableSteps)) {
      return Check::Violated(path.Field("control_period"),
                             "such that control_period / dt <= 2^53 = 9007199254740992 steps",
                             ratio);
    }
    if (std::round(ratio) < 1 || std::abs(ratio - std::round(ratio)) > 1e-9 * ratio) {
      return Check::Violated(path.Field("control_period"),
                             absl::StrCat("a multiple of dt = ", base::Shortest(o.dt)),
                             o.control_period);
    }
  }
  if (absl::Status s = Check::AtLeast(path.Field("decimation"), o.decimation, 1); !s.ok()) {
    return s;
  }
  if (absl::Status s = Check::Positive(path.Field("max_joint_velocity"), o.max_joint_velocity);
      !s.ok()) {
    return s;
  }
  return Check::Positive(path.Field("settle_band"), o.settle_band);
}

// Compiles open-loop torques with the scenes' expression engine, reading the measured state
// (the sensor chain's when the run has sensor faults, else the plant's).
class PlantExpressions final : public controllers::ExpressionCompiler {
 public:
  PlantExpressions(const scenes::Plant* plant, const scenes::SensorChain* sensors,
                   const std::map<std::string, double>* constants)
      : plant_(plant), sensors_(sensors), constants_(constants) {}

  absl::StatusOr<controllers::OpenLoop::Profile> CompileTorques(
      const std::vector<std::string>& expressions, const FieldPath& path) override {
    const int m = plant_->dof();
    auto context = std::make_shared<scenes::ExpressionContext>(m);
    context->SetConstants(*constants_);
    std::vector<int> ids;
    for (std::size_t i = 0; i < expressions.size(); ++i) {
      auto id = context->Compile(expressions[i], path.Index(i).str());
      if (!id.ok()) return id.status();
      ids.push_back(*id);
    }
    const scenes::Plant* plant = plant_;
    const scenes::SensorChain* sensors = sensors_->empty() ? nullptr : sensors_;
    return [context, plant, sensors, ids](double t, Eigen::Ref<VectorXd> out) {
      if (sensors != nullptr) {
        context->Set(t, sensors->q(), sensors->dq());
      } else {
        context->Set(t, plant->q(), plant->dq());
      }
      for (std::size_t i = 0; i < ids.size(); ++i) {
        out[static_cast<Eigen::Index>(i)] = context->Evaluate(ids[i]);
      }
    };
  }

 private:
  const scenes::Plant* plant_;
  const scenes::SensorChain* sensors_;
  const std::map<std::string, double>* constants_;  // the scenario's params
};

}  // namespace

std::string_view EndReasonName(EndReason reason) {
  switch (reason) {
    case EndReason::kCompleted: return "completed";
    case EndReason::kDiverged: return "diverged";
    case EndReason::kCancelled: return "cancelled";
  }
  return "unknown";
}

Trajectory::Trajectory(const Simulation& sim) { Layout(sim.signals(), sim.expected_samples()); }

void Trajectory::Layout(std::span<const SignalInfo> signals, std::int64_t reserve) {
  signals_.assign(signals.begin(), signals.end());
  columns_.assign(signals_.size(), {});
  tail_columns_.assign(signals_.size(), {});
  slots_.clear();
  std::size_t sample_width = 0;
  for (std::size_t c = 0; c < signals_.size(); ++c) {
    const auto width = static_cast<std::size_t>(signals_[c].width);
    slots_.push_back({kBlockRows * sample_width, width});
    sample_width += width;
    columns_[c].reserve(static_cast<std::size_t>(reserve) * width);
    if (reserve > 0) tail_columns_[c].reserve((kDivergenceTailSteps + 1) * width);
  }
  block_.assign(kBlockRows * sample_width, 0.0);
  block_rows_ = 0;
}

void Trajectory::OnStart(std::span<const SignalInfo> signals) {
  if (!std::equal(signals.begin(), signals.end(), signals_.begin(), signals_.end())) {
    Layout(signals, 0);
  }
}

namespace {
// Copies a signal's 1 or m values: a recorded sample into the trajectory's block, and a held
// sample. For the widths of up to 4 joints an inline copy, since a memmove call costs more than
// copying so few values (the divergence tail's ring gathers value by value instead: PushTail).
inline void CopyValues(const double* from, int width, double* to) {
  switch (width) {
    case 4: to[3] = from[3]; [[fallthrough]];
    case 3: to[2] = from[2]; [[fallthrough]];
    case 2: to[1] = from[1]; [[fallthrough]];
    case 1: to[0] = from[0]; [[fallthrough]];
    case 0: return;
    default: std::copy_n(from, width, to);
  }
}

// Appends a signal's 1 or m values one by one: within the reserved capacity a push_back is a
// store, where insert() calls memmove, which costs more than the copy of so few values.
void AppendValues(const double* v, int width, std::vector<double>& column) {
  for (int j = 0; j < width; ++j) column.push_back(v[j]);
}
}  // namespace

bool Trajectory::OnSample(const SampleView& x) {
  double* const block = block_.data();
  const double* const* values = x.values.data();
  for (std::size_t c = 0, n = slots_.size(); c < n; ++c) {
    const Slot slot = slots_[c];
    CopyValues(values[c], static_cast<int>(slot.width),
               block + slot.block_offset + block_rows_ * slot.width);
  }
  if (++block_rows_ == kBlockRows) Flush();
  return true;
}

void Trajectory::OnEnd() { Flush(); }

void Trajectory::Flush() {
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    const double* first = block_.data() + slots_[c].block_offset;
    // Within the reserved capacity: one copy, no reallocation.
    columns_[c].insert(columns_[c].end(), first, first + block_rows_ * slots_[c].width);
  }
  block_rows_ = 0;
}

void Trajectory::OnTailSample(const SampleView& x) {
  for (std::size_t c = 0; c < tail_columns_.size(); ++c) {
    AppendValues(x.values[c], signals_[c].width, tail_columns_[c]);
  }
}

void Trajectory::clear() {
  for (std::vector<double>& column : columns_) column.clear();
  for (std::vector<double>& column : tail_columns_) column.clear();
  block_rows_ = 0;
}

std::int64_t Trajectory::size() const {
  return columns_.empty() ? 0 : static_cast<std::int64_t>(columns_.front().size());
}

std::int64_t Trajectory::tail_size() const {
  return tail_columns_.empty() ? 0 : static_cast<std::int64_t>(tail_columns_.front().size());
}

const std::vector<double>* Trajectory::tail_column(std::string_view name) const {
  for (std::size_t c = 0; c < signals_.size(); ++c) {
    if (signals_[c].name == name) return &tail_columns_[c];
  }
  return nullptr;
}

const std::vector<double>* Trajectory::column(std::string_view name) const {
  for (std::size_t c = 0; c < signals_.size(); ++c) {
    if (signals_[c].name == name) return &columns_[c];
  }
  return nullptr;
}


struct Simulation::Impl {
  scenarios::Scenario scenario;
  int m{0};
  std::int64_t steps{0};
  std::int64_t control_every{1};
  double control_period{0};
  std::unique_ptr<scenes::Plant> plant;
  std::unique_ptr<scenes::FaultModel> faults;  // the paper's stage (af)
  scenes::ActuatorChain actuators;  // the stages around it (scenes/fault_chains.h)
  scenes::SensorChain sensors;      // what the law reads; empty: the true state
  double fault_time{scenes::kForever};  // the first fault switch of either
  std::unique_ptr<scenes::Reference> reference;
  std::unique_ptr<controllers::Controller> controller;
  std::vector<SignalInfo> signals;  // RunSignals(): the loop's, then the controller's
  std::vector<MetricInfo> metric_infos;
  std::unique_ptr<ControllabilityMonitor> controllability;  // null: not measured
  std::unique_ptr<DivergenceWatch> divergence;
  std::vector<std::string> warnings;
  // Loop buffers, dim m: allocated once here, reused by every step.
  VectorXd q_ref, dq_ref, ddq_ref, e, u, u_a, rho;
  VectorXd u_delayed;  // u with the delayed actuators' u(t − τ) (a run with a delay only)
  std::vector<double> law_states;  // the controller's signals of its last update
  double sample_t{0};              // t of the sample being recorded
  // The envelopes of u and u_a over the window of the sample being recorded.
  VectorXd u_min, u_max, u_a_min, u_a_max;
  // One pointer per signal: into the loop's buffers (live), and into pending_row, the copy a
  // sample keeps while its decimation window runs (decimation > 1 only).
  std::vector<const double*> live_values, pending_values;
  std::vector<double> pending_row;
  // λ*_m, λ*_M of the last control tick (kControllabilitySignals; measured runs only).
  double lambda_min{std::numeric_limits<double>::quiet_NaN()};
  double lambda_max{std::numeric_limits<double>::quiet_NaN()};
  std::size_t first_state{0};  // index of the controller's first signal in `signals`
  std::vector<LoopValue> loop_sources;  // of signals [0, first_state), from the signal table
  // The divergence tail (decimation > 1 with a sink): every step's values of every signal, from
  // tail_sources (live_values with the envelopes on u and u_a: a step is its own window, and t
  // from tail_t), into a ring of kDivergenceTailSteps rows, allocated once.
  std::vector<const double*> tail_sources, tail_view;
  std::vector<const double*> tail_scalars;  // tail_sources value by value: a ring row's sources
  std::vector<std::size_t> row_offsets;  // of each signal in a row (and in pending_row)
  std::vector<double> tail_ring;
  double tail_t{0};
  // Plant events (scene.payloads, in time order): the next one's index and the step it applies
  // before (the first k with k·dt ≥ t, as a fault segment's start); −1: none left.
  std::size_t next_payload{0};
  std::int64_t next_event_step{-1};
  void StartPlantEvents();
  void ApplyPlantEvents(std::int64_t k);
  std::size_t ring_rows{0};   // the ring's capacity in this run
  std::size_t ring_next{0};   // the row the next step goes to
  std::int64_t ring_steps{0};  // steps pushed since the run began

  // Copies this step's values into the ring.
  void PushTail(double t) {
    tail_t = t;
    double* row = tail_ring.data() + ring_next * row_offsets.back();
    // A gather of single values: with a copy per signal dispatched on its width, recording at
    // 1 kHz cost 1.10x an unrecorded run (BM_ClosedLoopStep/decimated), with the gather 1.02x.
    const double* const* from = tail_scalars.data();
    for (std::size_t i = 0, n = tail_scalars.size(); i < n; ++i) row[i] = *from[i];
    if (++ring_next == ring_rows) ring_next = 0;
    ++ring_steps;
  }

  // The buffer of a loop signal's live values (its envelopes are u and u_a themselves at
  // decimation 1) and of its divergence-tail values (a step is its own window).
  const double* Live(LoopValue source, bool every_step) const;
  const double* TailSource(LoopValue source) const;
  // Points live_values at the buffers (the plant's q and q̇ are stable after Reset()), and
  // pending_values into pending_row (the envelopes stay in their buffers).
  void BindSample(std::int64_t decimation);
  // The envelopes over the sample's window: restarted at a recorded step, widened otherwise.
  void UpdateEnvelopes(bool restart);
  // The true state after a step: non-finite τ_d, q, q̇ or |q̇_i| over the bound, as the signal
  // and what was seen; nullopt when it is fine.
  struct Seen {
    std::string signal;
    std::string detail;
  };
  std::optional<Seen> WatchState(double t, double t_next) const;
  // Every state back to the start of a run (the same scenario gives the same bits); the tail's
  // ring allocated by the first run that keeps one.
  void Reset(bool keep_tail);
  // A diverged run's tail to `sink`: the ring's steps, oldest first, then the diverging state.
  void EmitTail(SampleSink& sink, RunResult& result);
  // Assumption 4's summary and its rows of the metric table.
  void AddControllability(RunResult& result);
  // Copies the live values of every signal but the envelopes into pending_row.
  void HoldSample();

  absl::Status BuildController(const FieldPath& path);
};

namespace {

// The first step k with k·dt ≥ t: the comparison a fault segment's start makes at t = k·dt.
std::int64_t FirstStepAtOrAfter(double t, double dt) {
  auto k = static_cast<std::int64_t>(std::ceil(t / dt));
  while (k > 0 && static_cast<double>(k - 1) * dt >= t) --k;
  while (static_cast<double>(k) * dt < t) ++k;
  return k;
}

}  // namespace

// The plant as built at the run's start (a run may follow another), the first event due.
void Simulation::Impl::StartPlantEvents() {
  const std::vector<scenes::PayloadSpec>& payloads = scenario.scene.payloads;
  next_payload = 0;
  next_event_step = -1;
  if (payloads.empty()) return;
  (void)plant->SetPayload(nullptr);  // accepted at Build
  next_event_step = FirstStepAtOrAfter(payloads.front().t, scenario.options.dt);
}

// Attaches every payload due at step k (the last one wins), then finds the next event's step.
void Simulation::Impl::ApplyPlantEvents(std::int64_t k) {
  const std::vector<scenes::PayloadSpec>& payloads = scenario.scene.payloads;
  const double dt = scenario.options.dt;
  while (next_payload < payloads.size() &&
         FirstStepAtOrAfter(payloads[next_payload].t, dt) <= k) {
    (void)plant->SetPayload(&payloads[next_payload]);  // accepted at Build
    ++next_payload;
  }
  next_event_step = next_payload < payloads.size()
                        ? FirstStepAtOrAfter(payloads[next_payload].t, dt)
                        : -1;
}

// The registry row of the scenario's law builds it; its errors name the fields under
// `path`.<law> ("controller.proposed.k: …", "runs[1].controller.pd.kp: …").
absl::Status Simulation::Impl::BuildController(const FieldPath& path) {
  auto row = controllers::FindController(scenario.controller.name, path);
  if (!row.ok()) return row.status();
  PlantExpressions expressions(plant.get(), &sensors, &scenario.params);
  const controllers::LawContext context{m, plant->nominal_model(), &expressions,
                                        path.Field((*row)->name)};
  auto built = (*row)->create(scenario.controller.params, context);
  if (!built.ok()) return built.status();
  controller = *std::move(built);
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<Simulation>> Simulation::Create(
    const scenarios::Scenario& scenario, const FieldPath& controller_path,
    const std::function<bool()>& cancelled) {
  return Build(scenario, controller_path, nullptr, cancelled);
}

absl::StatusOr<std::unique_ptr<Simulation>> Simulation::Create(
    const scenarios::Scenario& scenario, std::unique_ptr<controllers::Controller> controller,
    const std::function<bool()>& cancelled) {
  return Build(scenario, FieldPath().Field("controller"), std::move(controller), cancelled);
}

absl::StatusOr<std::unique_ptr<Simulation>> Simulation::Build(
    const scenarios::Scenario& scenario, const FieldPath& controller_path,
    std::unique_ptr<controllers::Controller> controller, const std::function<bool()>& cancelled) {
  const bool supplied = controller != nullptr;
  auto impl = std::make_unique<Impl>();
  impl->scenario = scenario;
  const scenarios::RunOptions& o = scenario.options;
  if (absl::Status s = ValidateOptions(o, FieldPath().Field("options")); !s.ok()) return s;

  // A URDF arm is parsed once here (if its spec carries no parse yet), for the checks and the
  // plant alike.
  scenes::ShareUrdfParse(&impl->scenario.scene.arm);
  const scenes::SceneSpec& scene = impl->scenario.scene;
  auto m = scenes::SceneDof(scene);
  if (!m.ok()) return m.status();
  impl->m = *m;
  // No scene.dq0: the arm starts at rest. Resolved here, so the RunHeader shows the zeros used.
  if (impl->scenario.scene.dq0.size() == 0) impl->scenario.scene.dq0 = Eigen::VectorXd::Zero(*m);
  auto plant = scenes::CreatePlant(scene);
  if (!plant.ok()) return plant.status();
  impl->plant = *std::move(plant);
  if (!scene.payloads.empty()) {  // the plant takes them (an arm), or says why not
    if (absl::Status st = impl->plant->SetPayload(&scene.payloads.front()); !st.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("scene.payloads: ", st.message()));
    }
    if (absl::Status st = impl->plant->SetPayload(nullptr); !st.ok()) return st;
    for (std::size_t i = 0; i < scene.payloads.size(); ++i) {
      impl->warnings.push_back(absl::StrFormat(
          "scene.payloads[%d]: at t = %g s the last link takes a %g kg payload: the plant's "
          "dynamics change during the run, beyond the paper's fixed (if unknown) arm; laws "
          "with a nominal model keep the arm as built",
          static_cast<int>(i), scene.payloads[i].t, scene.payloads[i].mass));
    }
  }
  // A URDF arm's effort limits as the saturation, when the scenario asks (plant_factory.h).
  if (absl::Status st = scenes::ApplyEffortLimits(scene, &impl->scenario.faults);
      !st.ok()) {
    return st;
  }
  auto faults = scenes::FaultModel::Create(impl->scenario.faults, impl->m,
                                           FieldPath().Field("faults"), impl->scenario.params);
  if (!faults.ok()) return faults.status();
  impl->faults = *std::move(faults);
  // The loop's times are k·dt: ρ(t) and ε(t) of t alone evaluated ahead, a block at a time.
  impl->faults->SetStepTimes(impl->scenario.options.dt);
  {
    const scenes::FaultCheckContext context{impl->m, o.dt, o.duration, &impl->scenario.faults};
    const FieldPath path = FieldPath().Field("faults");
    auto actuators = scenes::ActuatorChain::Create(impl->scenario.faults, context, path);
    if (!actuators.ok()) return actuators.status();
    impl->actuators = *std::move(actuators);
    const double period = o.control_period > 0 ? o.control_period : o.dt;
    auto sensors = scenes::SensorChain::Create(impl->scenario.faults, context, period, path);
    if (!sensors.ok()) return sensors.status();
    impl->sensors = *std::move(sensors);
    impl->fault_time = std::min(impl->faults->first_fault_time(),
                                scenes::FirstStageFaultTime(impl->scenario.faults));
    for (std::string& w : scenes::StageFaultWarnings(impl->scenario.faults, path)) {
      impl->warnings.push_back(std::move(w));
    }
  }
  auto reference = scenes::Reference::Create(scenario.reference, impl->m,
                                             FieldPath().Field("reference"), scenario.params);
  if (!reference.ok()) return reference.status();
  impl->reference = *std::move(reference);
  impl->reference->SetStepTimes(impl->scenario.options.dt);  // q_d(t) too
  if (controller == nullptr) {
    if (absl::Status s = impl->BuildController(controller_path); !s.ok()) return s;
  } else if (controller->dof() != impl->m) {
    return absl::InvalidArgumentError(absl::StrCat(controller_path.str(),
                                                   ": must have dof ", impl->m,
                                                   " (the scene's), got ", controller->dof()));
  } else {
    impl->controller = std::move(controller);
  }

  impl->steps = std::llround(o.duration / o.dt);
  impl->control_period = o.control_period > 0 ? o.control_period : o.dt;
  impl->control_every = std::max<std::int64_t>(1, std::llround(impl->control_period / o.dt));
  // The controller integrates its states over exactly the held interval.
  impl->control_period = static_cast<double>(impl->control_every) * o.dt;
  for (VectorXd* v :
       {&impl->q_ref, &impl->dq_ref, &impl->ddq_ref, &impl->e, &impl->u, &impl->u_a, &impl->rho,
        &impl->u_delayed, &impl->u_min, &impl->u_max, &impl->u_a_min, &impl->u_a_max}) {
    v->setZero(impl->m);
  }
  const std::span<const controllers::StateInfo> states = impl->controller->states();
  const scenes::PlantUnits units = impl->plant->units();
  const bool measure_controllability = o.controllability.alpha != scenarios::AlphaKind::kOff;
  impl->signals =
      RunSignals(impl->m, units, states, measure_controllability, !impl->sensors.empty());
  for (const SignalInfo& signal : impl->signals) {
    if (signal.source != SignalSource::kLoop) break;
    impl->loop_sources.push_back(FindLoopSignal(signal.name)->source);
  }
  impl->first_state = impl->loop_sources.size();
  for (std::size_t i = 0; i < impl->signals.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (impl->signals[i].name == impl->signals[j].name) {
        return absl::InternalError(absl::StrCat("the controller ", scenario.controller.name,
                                                " declares a signal named ", impl->signals[i].name,
                                                ", which the run already records"));
      }
    }
  }
  impl->metric_infos = RunMetrics(impl->m, units, states,
                                  o.controllability.alpha != scenarios::AlphaKind::kOff);
  impl->law_states.assign(static_cast<std::size_t>(controllers::StatesWidth(states, impl->m)),
                          std::numeric_limits<double>::quiet_NaN());
  impl->live_values.resize(impl->signals.size());
  impl->pending_values.resize(impl->signals.size());
  impl->pending_row.resize(static_cast<std::size_t>(SampleWidth(impl->signals)));
  impl->tail_sources.resize(impl->signals.size());
  impl->tail_view.resize(impl->signals.size());
  impl->row_offsets.assign(1, 0);
  for (const SignalInfo& signal : impl->signals) {
    impl->row_offsets.push_back(impl->row_offsets.back() + static_cast<std::size_t>(signal.width));
  }
  if (o.controllability.alpha != scenarios::AlphaKind::kOff) {
    auto monitor = ControllabilityMonitor::Create(o.controllability, impl->m,
                                                  scenario.faults.polarity,
                                                  impl->plant->has_mass_matrix(),
                                                  scenario.params);
    if (!monitor.ok()) return monitor.status();
    impl->controllability = *std::move(monitor);
  }
  // The check before the run: ρ_i(t) at the control ticks against the PLOE model 0 < ρ ≤ 1.
  DivergenceSetting setting;
  auto violations =
      CheckRhoProfiles(*impl->faults, impl->m, impl->control_period,
                       (impl->steps + impl->control_every - 1) / impl->control_every,
                       scene.q0, scene.dq0, cancelled);
  if (!violations.ok()) return violations.status();
  setting.rho_violations = *std::move(violations);
  for (const RhoViolation& v : setting.rho_violations) impl->warnings.push_back(RhoWarning(v));
  if (scene.kind == scenes::SceneKind::kArm && scene.arm.parsed_urdf != nullptr) {
    const absl::StatusOr<scenes::Chain>& chain = scene.arm.parsed_urdf->chain();
    if (chain.ok() && !chain->ignored_elements.empty()) {
      impl->warnings.push_back(absl::StrCat(
          "urdf: read past, not simulated: ", absl::StrJoin(chain->ignored_elements, ", "),
          " (the arm has no geometry and no contact; its actuators are ideal joint torques)"));
    }
  }
  setting.dt = o.dt;
  setting.control_period = impl->control_period;
  setting.polarity = scenario.faults.polarity;
  // A law with a Nussbaum gain (it declares ħ) searches the direction; the registry's others
  // assume b = +1. A supplied law (a client's) is not known to assume either.
  const bool nussbaum = std::any_of(states.begin(), states.end(), [](const auto& s) {
    return s.role == controllers::StateRole::kNussbaumGain;
  });
  setting.known_direction = !supplied && !nussbaum;
  setting.controller = supplied ? std::string("the client's law") : scenario.controller.name;
  setting.input_unit = std::string(units.input);
  // The limits the run applies (a URDF arm's effort limits included).
  const std::vector<double>& limits = impl->scenario.faults.saturation_limits;
  if (!limits.empty()) {
    setting.saturation =
        Eigen::Map<const VectorXd>(limits.data(), static_cast<Eigen::Index>(limits.size()));
  }
  impl->divergence = std::make_unique<DivergenceWatch>(impl->m, std::move(setting), states);
  return std::unique_ptr<Simulation>(new Simulation(std::move(impl)));
}

Simulation::Simulation(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Simulation::~Simulation() = default;

int Simulation::dof() const { return impl_->m; }
const scenarios::Scenario& Simulation::scenario() const { return impl_->scenario; }
const std::vector<SignalInfo>& Simulation::signals() const { return impl_->signals; }
const std::vector<MetricInfo>& Simulation::metrics() const { return impl_->metric_infos; }

std::int64_t Simulation::total_steps() const { return impl_->steps; }
const std::vector<std::string>& Simulation::warnings() const { return impl_->warnings; }
std::int64_t Simulation::expected_samples() const {
  const std::int64_t d = impl_->scenario.options.decimation;
  return (impl_->steps + d - 1) / d;
}

namespace {

bool IsEnvelope(LoopValue source) {
  return source == LoopValue::kUMin || source == LoopValue::kUMax ||
         source == LoopValue::kUaMin || source == LoopValue::kUaMax;
}

}  // namespace

const double* Simulation::Impl::Live(LoopValue source, bool every_step) const {
  switch (source) {
    case LoopValue::kTime: return &sample_t;
    case LoopValue::kQ: return plant->q().data();
    case LoopValue::kDq: return plant->dq().data();
    case LoopValue::kQRef: return q_ref.data();
    case LoopValue::kError: return e.data();
    case LoopValue::kU: return u.data();
    case LoopValue::kUa: return u_a.data();
    case LoopValue::kRho: return rho.data();
    case LoopValue::kUMin: return every_step ? u.data() : u_min.data();
    case LoopValue::kUMax: return every_step ? u.data() : u_max.data();
    case LoopValue::kUaMin: return every_step ? u_a.data() : u_a_min.data();
    case LoopValue::kUaMax: return every_step ? u_a.data() : u_a_max.data();
    case LoopValue::kLambdaMin: return &lambda_min;
    case LoopValue::kLambdaMax: return &lambda_max;
    case LoopValue::kQMeasured: return sensors.q().data();
    case LoopValue::kDqMeasured: return sensors.dq().data();
  }
  return nullptr;
}

const double* Simulation::Impl::TailSource(LoopValue source) const {
  if (source == LoopValue::kTime) return &tail_t;
  return Live(source, /*every_step=*/true);
}

void Simulation::Impl::BindSample(std::int64_t decimation) {
  // The loop's signals from their table rows' sources, then the controller's states() (their
  // values, consecutive).
  const bool every_step = decimation == 1;
  std::size_t c = 0;
  for (; c < first_state; ++c) {
    live_values[c] = Live(loop_sources[c], every_step);
    tail_sources[c] = TailSource(loop_sources[c]);
  }
  const double* state = law_states.data();
  for (; c < signals.size(); ++c) {
    live_values[c] = state;
    tail_sources[c] = state;
    state += signals[c].width;
  }
  double* held = pending_row.data();
  for (c = 0; c < signals.size(); ++c) {
    const bool envelope = c < first_state && IsEnvelope(loop_sources[c]);
    pending_values[c] = envelope ? live_values[c] : held;
    held += signals[c].width;
  }
  tail_scalars.clear();  // keeps its capacity: a later run allocates nothing
  for (c = 0; c < signals.size(); ++c) {
    for (int j = 0; j < signals[c].width; ++j) tail_scalars.push_back(tail_sources[c] + j);
  }
}

void Simulation::Impl::HoldSample() {
  for (std::size_t c = 0; c < signals.size(); ++c) {
    if (c < first_state && IsEnvelope(loop_sources[c])) continue;
    CopyValues(live_values[c], signals[c].width, pending_row.data() + row_offsets[c]);
  }
}

void Simulation::Impl::UpdateEnvelopes(bool restart) {
  if (restart) {
    u_min = u;
    u_max = u;
    u_a_min = u_a;
    u_a_max = u_a;
  } else {
    u_min = u_min.cwiseMin(u);
    u_max = u_max.cwiseMax(u);
    u_a_min = u_a_min.cwiseMin(u_a);
    u_a_max = u_a_max.cwiseMax(u_a);
  }
}

namespace {

// First non-finite entry of v, or −1.
Eigen::Index FirstNonFinite(const VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) return i;
  }
  return -1;
}

// The option confirm_divergence: runs the scenario again at dt/2 (the control period stays what
// it was: a given period is a multiple of dt/2 too, and 0 follows dt) and says how that ended.
void ConfirmAtHalfStep(const scenarios::Scenario& scenario, const std::function<bool()>& cancelled,
                       int poll_steps, RunResult* result) {
  scenarios::Scenario half = scenario;
  half.options.dt = scenario.options.dt / 2;
  half.options.confirm_divergence = false;
  auto sim = Simulation::Create(half, FieldPath().Field("controller"), cancelled);
  if (!sim.ok()) {
    absl::StrAppend(&result->detail, " [re-run at dt/2 not possible: ", sim.status().message(),
                    "]");
    return;
  }
  const RunResult again = (*sim)->Run(nullptr, cancelled, poll_steps);
  switch (again.reason) {
    case EndReason::kDiverged:
      absl::StrAppendFormat(&result->detail,
                            " [re-run at dt/2 = %g s: diverged too, at t = %.6g s (%s)]",
                            half.options.dt, again.end_time,
                            std::string(DivergenceCauseName(again.cause)));
      break;
    case EndReason::kCompleted:
      absl::StrAppendFormat(&result->detail,
                            " [re-run at dt/2 = %g s: completed%s]", half.options.dt,
                            result->cause == DivergenceCause::kStep
                                ? ": the step was the cause"
                                : ", so the step mattered after all");
      break;
    case EndReason::kCancelled:
      absl::StrAppend(&result->detail, " [re-run at dt/2 cancelled]");
      break;
  }
}

}  // namespace

std::optional<Simulation::Impl::Seen> Simulation::Impl::WatchState(double t,
                                                                   double t_next) const {
  const VectorXd& q = plant->q();
  const VectorXd& dq = plant->dq();
  if (const int i = faults->disturbance_error(); i >= 0) {
    return Seen{absl::StrCat("tau_d", i + 1),
                absl::StrFormat("tau_d%d is not finite at t = %.6g s", i + 1, t)};
  }
  if (const Eigen::Index i = FirstNonFinite(q); i >= 0) {
    return Seen{absl::StrCat("q", i + 1),
                absl::StrFormat("q%d = %g is not finite at t = %.6g s", i + 1, q[i], t_next)};
  }
  if (const Eigen::Index i = FirstNonFinite(dq); i >= 0) {
    return Seen{absl::StrCat("dq", i + 1),
                absl::StrFormat("dq%d = %g is not finite at t = %.6g s", i + 1, dq[i], t_next)};
  }
  Eigen::Index fastest = 0;
  const double bound = scenario.options.max_joint_velocity;
  if (dq.cwiseAbs().maxCoeff(&fastest) > bound) {
    const std::string name = absl::StrCat("dq", fastest + 1);
    // In the plant's unit of q̇ (rad/s on a revolute arm, 1/s on the analytic plants).
    std::string unit;
    for (const SignalInfo& signal : signals) {
      if (signal.name == "dq" && !signal.unit.empty()) unit = " " + signal.unit;
    }
    return Seen{name, absl::StrFormat("%s = %.4g%s is over the bound %g%s at t = %.6g s", name,
                                      dq[fastest], unit, bound, unit, t_next)};
  }
  return std::nullopt;
}

void Simulation::Impl::Reset(bool keep_tail) {
  StartPlantEvents();  // the plant as built: a payload of the last run is taken off
  plant->Reset(scenario.scene.q0, scenario.scene.dq0);
  controller->reset();
  u.setZero();
  faults->ClearDisturbanceError();
  actuators.Reset();
  sensors.Reset();
  std::fill(law_states.begin(), law_states.end(), std::numeric_limits<double>::quiet_NaN());
  lambda_min = lambda_max = std::numeric_limits<double>::quiet_NaN();
  BindSample(scenario.options.decimation);
  // The divergence tail's ring: only when recording, and only with decimation > 1 (otherwise
  // every step is a regular sample already).
  ring_rows = keep_tail ? static_cast<std::size_t>(kDivergenceTailSteps) : 0;
  if (tail_ring.size() < ring_rows * row_offsets.back()) {
    tail_ring.resize(ring_rows * row_offsets.back());
  }
  ring_next = 0;
  ring_steps = 0;
  if (controllability) controllability->Reset();
  divergence->Reset();
}

void Simulation::Impl::EmitTail(SampleSink& sink, RunResult& result) {
  // The last kDivergenceTailSteps steps (every step when fewer), oldest first: the same
  // window at every decimation, so the regular samples inside it appear again at full rate.
  const auto rows = static_cast<std::int64_t>(ring_rows);
  const std::int64_t first = std::max<std::int64_t>(0, ring_steps - rows);
  for (std::int64_t step = first; step < ring_steps; ++step) {
    const std::int64_t back = ring_steps - step;  // 1: the newest row
    const auto row = static_cast<std::size_t>(
        (static_cast<std::int64_t>(ring_next) - back + rows) % rows);
    const double* values = tail_ring.data() + row * row_offsets.back();
    for (std::size_t c = 0; c < signals.size(); ++c) {
      tail_view[c] = values + row_offsets[c];
    }
    sink.OnTailSample({tail_view});
    ++result.tail_samples;
  }
  // The diverging state itself, with the reference and the error at the divergence time.
  tail_t = result.end_time;
  reference->Evaluate(result.end_time, q_ref, dq_ref, ddq_ref);
  e.noalias() = plant->q() - q_ref;
  sink.OnTailSample({tail_sources});
  ++result.tail_samples;
}

void Simulation::Impl::AddControllability(RunResult& result) {
  result.controllability = controllability->Finish();
  // Its rows of the metric table.
  const ControllabilityResult& a4 = result.controllability;
  Metrics& out = result.metrics;
  out.controllability_min_margin = a4.min_margin;
  out.controllability_fail_fraction = a4.fail_fraction;
  out.controllability_first_violation_time = a4.first_violation_time;
  out.controllability_last_violation_time = a4.last_violation_time;
  out.controllability_lambda_min = a4.lambda_min_min;
  out.controllability_lambda_max = a4.lambda_max_max;
  out.alpha_min_eigenvalue = a4.alpha_min_eigenvalue;
  out.alpha_first_not_positive_time = a4.alpha_first_not_positive_time;
}

// A run between Begin() and Finish(): what Run()'s loop carries from one step to the next.
struct Simulation::Running {
  SampleSink* sink{nullptr};
  std::function<bool()> cancelled;
  int poll_steps{1000};
  std::chrono::steady_clock::time_point wall_start;
  RunResult result;
  std::optional<MetricsAccumulator> metrics;
  bool keep_tail{false};
  bool pending{false};  // a held sample awaits the end of its window
  std::int64_t until_control{0}, until_sample{0}, until_poll{1};
  std::int64_t k{0};
  // Advance() stopped at step k's control tick before the law's compute (its input measured).
  bool awaiting_law{false};
  bool ended{false};  // the loop is over: only Finish() is left
};

void Simulation::Begin(SampleSink* sink, std::function<bool()> cancelled, int poll_steps) {
  Impl& x = *impl_;
  const scenarios::RunOptions& o = x.scenario.options;
  running_ = std::make_unique<Running>();
  Running& r = *running_;
  r.sink = sink;
  r.cancelled = std::move(cancelled);
  r.poll_steps = poll_steps;
  r.wall_start = std::chrono::steady_clock::now();
  r.result.fault_time = x.fault_time;
  r.metrics.emplace(x.m, o.dt, o.duration, r.result.fault_time, o.settle_band,
                    x.controller->states(), x.faults->saturation_limits());
  r.keep_tail = sink != nullptr && o.decimation > 1;
  x.Reset(r.keep_tail);
  if (sink != nullptr) sink->OnStart(x.signals);
  r.until_poll = std::max(1, poll_steps);
}

controllers::ControlInput Simulation::awaited_input() const {
  const Impl& x = *impl_;
  const bool measured = !x.sensors.empty();
  return {static_cast<double>(running_->k) * x.scenario.options.dt,
          measured ? x.sensors.q() : x.plant->q(), measured ? x.sensors.dq() : x.plant->dq(),
          x.q_ref, x.dq_ref, x.ddq_ref};
}

Simulation::Progress Simulation::Advance(std::int64_t max_steps, bool pause_for_law) {
  Impl& x = *impl_;
  Running& r = *running_;
  if (r.ended) return Progress::kEnded;
  if (r.awaiting_law && pause_for_law && !x.controller->ready()) return Progress::kAwaitingLaw;
  const scenarios::RunOptions& o = x.scenario.options;
  RunResult& result = r.result;
  MetricsAccumulator& metrics = *r.metrics;
  SampleSink* const sink = r.sink;
  const std::function<bool()>& cancelled = r.cancelled;
  scenes::Disturbance* disturbance = x.faults->has_disturbance() ? x.faults.get() : nullptr;
  // Decimation 1: every sample is emitted at once from the live buffers. Otherwise a sample is
  // held (copied) at its step and emitted when its window's last step has updated the envelopes.
  const bool hold = o.decimation > 1;
  const std::span<const double* const> sample_values(hold ? x.pending_values : x.live_values);
  const std::span<double> law_states(x.law_states);
  const std::int64_t decimation = o.decimation;
  const std::int64_t poll = std::max(1, r.poll_steps);
  // What was seen, then why (sim/divergence.h): the signal, its value and the time, then the
  // cause with its evidence.
  const auto diverge = [&](std::string signal, std::string detail, double t) {
    result.reason = EndReason::kDiverged;
    result.diverged_signal = std::move(signal);
    result.end_time = t;
    // What the watch saw and why (sim/divergence.h), with the law's ζ and ħ at its last update
    // when it declares them.
    const Diagnosis diagnosis = x.divergence->Explain(t, law_states);
    result.cause = diagnosis.cause;
    result.detail = absl::StrCat(detail, ": ", diagnosis.text);
  };

  // The stages: reference → sensor chain → controller → actuator chain → plant, then the
  // watch of the true state. Countdowns instead of k % n: two 64-bit divisions per step are
  // measurable here. The loop's counters live in locals while it runs (Running keeps them
  // between calls).
  const VectorXd& q = x.plant->q();
  const VectorXd& dq = x.plant->dq();
  const bool measured = !x.sensors.empty();
  const VectorXd& q_law = measured ? x.sensors.q() : q;
  const VectorXd& dq_law = measured ? x.sensors.dq() : dq;
  const bool delayed = x.actuators.has_delay();
  const VectorXd& command = delayed ? x.u_delayed : x.u;
  const bool shaped = !x.actuators.empty();
  std::int64_t until_control = r.until_control, until_sample = r.until_sample,
               until_poll = r.until_poll;
  bool pending = r.pending;
  std::int64_t k = r.k;
  const std::int64_t stop_at = max_steps >= x.steps - k ? x.steps : k + max_steps;
  bool resume_at_law = std::exchange(r.awaiting_law, false);
  bool ended = true;  // unless the budget or the law stops the loop first
  for (; k < x.steps; ++k) {
    if (k == stop_at) {
      ended = false;
      break;
    }
    const double t = static_cast<double>(k) * o.dt;
    bool new_control = true;
    if (!std::exchange(resume_at_law, false)) {
      if (k == x.next_event_step) x.ApplyPlantEvents(k);
      if (!x.reference->Evaluate(t, x.q_ref, x.dq_ref, x.ddq_ref)) {
        diverge("q_ref", absl::StrFormat("the reference is not finite at t = %.6g s", t), t);
        break;
      }
      new_control = until_control == 0;
      until_control = (new_control ? x.control_every : until_control) - 1;
      if (new_control) {
        if (measured) x.sensors.Measure(t, q, dq);
        if (pause_for_law && !x.controller->ready()) {
          r.awaiting_law = true;
          ended = false;
          break;
        }
      }
    }
    if (new_control) {
      x.controller->compute({t, q_law, dq_law, x.q_ref, x.dq_ref, x.ddq_ref}, x.control_period,
                            x.u, law_states);
      if (const Eigen::Index i = FirstNonFinite(x.u); i >= 0) {
        const std::string name = absl::StrCat("u", i + 1);
        diverge(name, absl::StrFormat("%s = %g is not finite at t = %.6g s", name, x.u[i], t), t);
        break;
      }
    }
    if (delayed) x.actuators.Delay(t, x.u, x.u_delayed);
    if (const auto bad = x.faults->Apply(t, q, dq, command, x.u_a, x.rho)) {
      const std::string name = bad->name();
      diverge(name, absl::StrFormat("%s is not finite at t = %.6g s", name, t), t);
      break;
    }
    if (shaped) x.actuators.Shape(t, x.u_a);
    x.e.noalias() = q - x.q_ref;
    if (new_control) {
      double margin = std::numeric_limits<double>::quiet_NaN();
      if (x.controllability) {
        x.controllability->Update(t, q, dq, *x.plant, x.rho);
        margin = x.controllability->margin();
        x.lambda_min = x.controllability->lambda_min();
        x.lambda_max = x.controllability->lambda_max();
      }
      x.divergence->OnControl(t, x.e, x.u, x.u_a, x.rho, law_states, margin, *x.plant);
    }
    metrics.Add(t, x.e, x.u, x.u_a, new_control, law_states);
    const bool record = until_sample == 0;
    until_sample = (record ? decimation : until_sample) - 1;
    if (record) {
      ++result.samples;
      x.sample_t = t;
      if (hold) {
        x.HoldSample();
        pending = true;
      }
    }
    if (hold) x.UpdateEnvelopes(record);
    // The sample's window ends with this step when the next one starts another (or the run).
    if (until_sample == 0 || k + 1 == x.steps) {
      if ((record || pending) && sink != nullptr && !sink->OnSample({sample_values})) {
        pending = false;
        result.reason = EndReason::kCancelled;
        result.end_time = t;
        break;
      }
      pending = false;
    }
    if (r.keep_tail) x.PushTail(t);
    x.plant->Step(t, o.dt, x.u_a, disturbance);

    const double t_next = static_cast<double>(k + 1) * o.dt;
    if (auto seen = x.WatchState(t, t_next)) {
      diverge(std::move(seen->signal), std::move(seen->detail), t_next);
      ++k;
      break;
    }
    if (--until_poll == 0) {
      until_poll = poll;
      if (cancelled && cancelled()) {
        result.reason = EndReason::kCancelled;
        result.end_time = t_next;
        ++k;
        break;
      }
    }
  }
  r.until_control = until_control;
  r.until_sample = until_sample;
  r.until_poll = until_poll;
  r.pending = pending;
  r.k = k;
  r.ended = ended;
  if (!ended) return r.awaiting_law ? Progress::kAwaitingLaw : Progress::kStepsTaken;
  return Progress::kEnded;
}

RunResult Simulation::Finish() {
  Impl& x = *impl_;
  const scenarios::RunOptions& o = x.scenario.options;
  Running& r = *running_;
  RunResult result = std::move(r.result);
  SampleSink* const sink = r.sink;
  const std::int64_t k = r.k;
  // A run that stopped inside a window still emits its sample, with the extremes seen so far.
  const bool hold = o.decimation > 1;
  if (r.pending && sink != nullptr) {
    sink->OnSample({std::span<const double* const>(hold ? x.pending_values : x.live_values)});
  }
  result.steps = k;
  if (result.reason == EndReason::kDiverged && sink != nullptr) x.EmitTail(*sink, result);
  if (sink != nullptr) sink->OnEnd();
  if (k == x.steps && result.reason == EndReason::kCompleted) {
    result.end_time = static_cast<double>(k) * o.dt;
  }
  result.metrics = r.metrics->Finish(result.end_time);
  if (x.controllability) x.AddControllability(result);
  if (result.reason == EndReason::kDiverged && o.confirm_divergence) {
    ConfirmAtHalfStep(x.scenario, r.cancelled, r.poll_steps, &result);
  }
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - r.wall_start).count();
  running_.reset();
  return result;
}

RunResult Simulation::Run(SampleSink* sink, const std::function<bool()>& cancelled,
                          int poll_steps) {
  Begin(sink, cancelled, poll_steps);
  Advance(std::numeric_limits<std::int64_t>::max(), /*pause_for_law=*/false);
  return Finish();
}

}  // namespace armbench::sim
