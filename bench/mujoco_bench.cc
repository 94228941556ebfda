// MuJoCo's bare mj_step on the same arms, for a side-by-side with BM_PlantStep and
// BM_ClosedLoopStep (built only when Debian's libmujoco-dev is installed). Like the Bullet plant:
// no contact, no joint limits (mjDSBL_CONSTRAINT), the preset's gravity, semi-implicit Euler, the
// same dt.
//   BM_MuJoCoStep/ur5-faults, panda7-faults: the bundled URDFs, a constant 0.5 N·m on every joint.
//   BM_MuJoCoStep/paper-arm3: an MJCF written from the preset's links (Table I), with the
//     preset's faults and disturbance written in C: u_a = ρ(t)·u + ε(t) (af) for u = 0.5 N·m and
//     τ_d(t, q̇) subtracted, as the closed loop applies them (the expressions are compared with
//     the preset's texts so that the C copy cannot drift). q_vs_bullet: the largest |q − q_Bullet|
//     after 100,000 steps (1 s) of both from q0 under a constant 0.5 N·m (the same arm:
//     round-off only).
//   BM_StepRatios/paper-arm3: the plant step, the closed-loop step (as BM_ClosedLoopStep: faults,
//     proposed, every step recorded, envelopes on) and MuJoCo's step, interleaved in each
//     iteration so that all three see the same machine load, in this thread's CPU time; prints
//     each side and the ratios
//     (bounds: closed_loop/plant ≤ 1.15, closed_loop/mujoco ≤ 1.2). least_loop: the
//     cheapest closed loop the product runs, in the same interleaving (pd, no faults, no
//     disturbance, nothing recorded: the reference, metrics and divergence watch around the
//     plant step); least_loop/plant is the floor under closed_loop/plant.

#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <cstring>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "controllers/registry.h"
#include "scenarios/presets.h"
#include "scenes/bullet_arm.h"
#include "scenes/model_catalogue.h"
#include "scenes/urdf_arm.h"
#include "sim/simulation.h"

namespace armbench::scenes {
namespace {

constexpr double kTorque = 0.5;  // [N·m] on every joint, as BM_PlantStep

// A model from XML text through MuJoCo's virtual file system (mjVFS is large: on the heap).
mjModel* LoadFromMemory(const std::string& file, const std::string& xml, std::string* error) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), file.c_str(), static_cast<int>(xml.size())) != 0) {
    *error = "mj_makeEmptyFileVFS failed";
    return nullptr;
  }
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), file.c_str())], xml.data(), xml.size());
  char text[1000] = "";
  mjModel* m = mj_loadXML(file.c_str(), vfs.get(), text, sizeof(text));
  mj_deleteVFS(vfs.get());
  if (m == nullptr) *error = text;
  return m;
}

// The serial chain of ArmSpec links as MJCF, body by body as ChainFromLinks builds it: joint i
// at the end of link i−1 (along its x axis), the COM at com_offset along x, the principal
// inertia about the COM in the link frame.
std::string ArmMjcf(const ArmSpec& arm) {
  std::string xml = "<mujoco model=\"arm\"><worldbody>";
  for (std::size_t i = 0; i < arm.links.size(); ++i) {
    const LinkSpec& l = arm.links[i];
    const double at = i == 0 ? 0.0 : arm.links[i - 1].length;
    absl::StrAppend(&xml, "<body pos=\"", at, " 0 0\"><joint type=\"hinge\" axis=\"",
                    l.joint_axis.x(), " ", l.joint_axis.y(), " ", l.joint_axis.z(),
                    "\"/><inertial pos=\"", l.com_offset, " 0 0\" mass=\"", l.mass,
                    "\" diaginertia=\"", l.inertia_diag.x(), " ", l.inertia_diag.y(), " ",
                    l.inertia_diag.z(), "\"/>");
  }
  for (std::size_t i = 0; i < arm.links.size(); ++i) xml += "</body>";
  xml += "</worldbody></mujoco>";
  return xml;
}

// The preset's model: a bundled URDF or the MJCF of its links, with the plant's options.
mjModel* PresetModel(const scenarios::Scenario& preset, std::string* error) {
  mjModel* m = nullptr;
  if (!preset.scene.arm.model.empty()) {
    const BundledModel* model = FindBundledModel(preset.scene.arm.model);
    if (model == nullptr) {
      *error = "no bundled model for the preset";
      return nullptr;
    }
    m = LoadFromMemory(std::string(model->name) + ".urdf", std::string(model->urdf), error);
  } else {
    m = LoadFromMemory("arm.xml", ArmMjcf(preset.scene.arm), error);
  }
  if (m == nullptr) return nullptr;
  m->opt.timestep = preset.options.dt;
  m->opt.integrator = mjINT_EULER;
  m->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT;
  for (int i = 0; i < 3; ++i) m->opt.gravity[i] = preset.scene.arm.gravity[i];
  return m;
}

// paper-arm3's faults (Section V-B) and disturbance in C, for u = kTorque on every joint:
// qfrc = ρ(t)·u + ε(t) − τ_d(t, q̇) (af). Each sinusoid of t is computed once, as C would.
void PaperArm3Forces(double t, const mjtNum* dq, mjtNum* qfrc) {
  const double st = std::sin(t), ct = std::cos(t), tht = std::tanh(t);
  const bool before = t < 5.0;
  const double rho[3] = {before ? 1 - 0.2 * tht : 0.8 + 0.05 * st,
                         before ? 0.9 + 0.1 * st : 0.2 + 0.05 * ct,
                         before ? 0.9 + 0.1 * ct : 0.2 - 0.05 * tht};
  const double eps[3] = {0.01 * std::tanh(2 * t), 0.01 * ct, 0.01 * std::sin(3 * t)};
  const double tau_d[3] = {0.02 * dq[0] * st, 0.02 * dq[1] * ct, 0.02 * dq[2] * st};
  for (int i = 0; i < 3; ++i) qfrc[i] = rho[i] * kTorque + eps[i] - tau_d[i];
}

// True when the preset's expressions are the ones PaperArm3Forces computes.
bool SameFaultsAsC(const scenarios::Scenario& s) {
  const char* rho[3][2] = {{"1-0.2*tanh(t)", "0.8+0.05*sin(t)"},
                           {"0.9+0.1*sin(t)", "0.2+0.05*cos(t)"},
                           {"0.9+0.1*cos(t)", "0.2-0.05*tanh(t)"}};
  const char* eps[3] = {"0.01*tanh(2*t)", "0.01*cos(t)", "0.01*sin(3*t)"};
  const char* tau_d[3] = {"0.02*dq1*sin(t)", "0.02*dq2*cos(t)", "0.02*dq3*sin(t)"};
  if (s.faults.actuators.size() != 3 || s.faults.disturbances.size() != 3) return false;
  for (int i = 0; i < 3; ++i) {
    const auto& seg = s.faults.actuators[static_cast<std::size_t>(i)].segments;
    if (seg.size() != 2 || seg[0].t_start != 0 || seg[0].t_end != 5.0 || seg[1].t_start != 5.0 ||
        seg[0].rho != rho[i][0] || seg[1].rho != rho[i][1] || seg[0].epsilon != eps[i] ||
        seg[1].epsilon != eps[i] || s.faults.disturbances[static_cast<std::size_t>(i)] != tau_d[i]) {
      return false;
    }
  }
  return s.faults.polarity == 1.0 && s.faults.saturation_limits.empty();
}

// mj_step on a preset's arm; paper-arm3 with its faults in C (above).
class MuJoCoArm {
 public:
  bool Load(const scenarios::Scenario& preset, std::string* error) {
    model_ = PresetModel(preset, error);
    if (model_ == nullptr) return false;
    data_ = mj_makeData(model_);
    faults_in_c_ = preset.name == "paper-arm3";
    if (faults_in_c_ && !SameFaultsAsC(preset)) {
      *error = "paper-arm3's faults differ from PaperArm3Forces: update the C copy";
      return false;
    }
    q0_ = preset.scene.q0;
    Reset();
    return true;
  }
  ~MuJoCoArm() {
    if (data_ != nullptr) mj_deleteData(data_);
    if (model_ != nullptr) mj_deleteModel(model_);
  }
  void Reset() {
    mj_resetData(model_, data_);
    for (int i = 0; i < model_->nq && i < q0_.size(); ++i) data_->qpos[i] = q0_[i];
    for (int i = 0; i < model_->nv; ++i) data_->qfrc_applied[i] = kTorque;
  }
  void Step() {
    if (faults_in_c_) PaperArm3Forces(data_->time, data_->qvel, data_->qfrc_applied);
    mj_step(model_, data_);
  }
  void StepConstant() { mj_step(model_, data_); }
  const mjModel& model() const { return *model_; }
  const mjData& data() const { return *data_; }

 private:
  mjModel* model_{nullptr};
  mjData* data_{nullptr};
  bool faults_in_c_{false};
  Eigen::VectorXd q0_;
};

std::unique_ptr<BulletArm> BulletFor(const scenarios::Scenario& preset, std::string* error) {
  auto chain = BuildChain(preset.scene.arm);
  if (!chain.ok()) {
    *error = std::string(chain.status().message());
    return nullptr;
  }
  auto arm = BulletArm::Create(*chain);
  if (!arm.ok()) {
    *error = std::string(arm.status().message());
    return nullptr;
  }
  (*arm)->Reset(preset.scene.q0, preset.scene.dq0);
  return *std::move(arm);
}

// Largest |q_MuJoCo − q_Bullet| after `steps` steps from q0 under the constant torque.
double QAgainstBullet(const scenarios::Scenario& preset, int steps, std::string* error) {
  MuJoCoArm mj;
  if (!mj.Load(preset, error)) return NAN;
  auto bullet = BulletFor(preset, error);
  if (bullet == nullptr) return NAN;
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(bullet->dof(), kTorque);
  for (int k = 0; k < steps; ++k) {
    mj.StepConstant();
    bullet->Step(k * preset.options.dt, preset.options.dt, u, nullptr);
  }
  double worst = 0;
  for (int i = 0; i < bullet->dof(); ++i) {
    worst = std::max(worst, std::abs(mj.data().qpos[i] - bullet->q()[i]));
  }
  return worst;
}

void BM_MuJoCoStep(benchmark::State& state, const char* preset_name) {
  auto preset = scenarios::FindPreset(preset_name);
  if (!preset.ok()) {
    state.SkipWithError(std::string(preset.status().message()).c_str());
    return;
  }
  std::string error;
  MuJoCoArm arm;
  if (!arm.Load(*preset, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  for (auto _ : state) {
    arm.Step();
    benchmark::DoNotOptimize(arm.data().qpos);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["dof"] = arm.model().nv;
  if (preset->scene.arm.model.empty()) {
    state.counters["q_vs_bullet"] = QAgainstBullet(*preset, 100000, &error);
  }
}
BENCHMARK_CAPTURE(BM_MuJoCoStep, paper-arm3, "paper-arm3");
BENCHMARK_CAPTURE(BM_MuJoCoStep, ur5-faults, "ur5-faults");
BENCHMARK_CAPTURE(BM_MuJoCoStep, panda7-faults, "panda7-faults");

// This thread's CPU time [s]: on a shared machine a preempted stretch is not counted (wall time
// would charge it to whichever side was running).
double ThreadSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void BM_StepRatios(benchmark::State& state, const char* preset_name, const char* controller) {
  auto preset = scenarios::FindPreset(preset_name);
  if (!preset.ok()) {
    state.SkipWithError(std::string(preset.status().message()).c_str());
    return;
  }
  std::string error;
  // The closed loop exactly as BM_ClosedLoopStep/paper-arm3: 2 s, every step recorded.
  scenarios::Scenario scenario = *preset;
  auto tuned = scenarios::TunedController(controller, preset_name);
  if (!tuned.ok()) {
    state.SkipWithError(std::string(tuned.status().message()).c_str());
    return;
  }
  scenario.controller = *tuned;
  scenario.options.duration = 2.0;
  scenario.options.decimation = 1;
  scenario.options.controllability.alpha = scenarios::AlphaKind::kOff;
  auto sim = sim::Simulation::Create(scenario);
  if (!sim.ok()) {
    state.SkipWithError(std::string(sim.status().message()).c_str());
    return;
  }
  sim::Trajectory trajectory(**sim);
  (*sim)->Run(&trajectory);  // warm-up: touches the storage's pages once
  scenarios::Scenario least = *preset;
  auto pd = scenarios::TunedController("pd", preset_name);
  if (!pd.ok()) {
    state.SkipWithError(std::string(pd.status().message()).c_str());
    return;
  }
  least.controller = *pd;
  least.options.duration = scenario.options.duration;
  least.options.controllability.alpha = scenarios::AlphaKind::kOff;
  least.faults = FaultScenarioSpec{};
  auto least_sim = sim::Simulation::Create(least);
  if (!least_sim.ok()) {
    state.SkipWithError(std::string(least_sim.status().message()).c_str());
    return;
  }
  const std::int64_t steps = (*sim)->total_steps();
  // Whole (pd does not diverge here) and as long as the closed loop's run.
  if ((*least_sim)->Run(nullptr).steps != steps) {
    state.SkipWithError("the least loop did not run as many steps as the closed loop");
    return;
  }
  auto bullet = BulletFor(*preset, &error);
  MuJoCoArm mj;
  if (bullet == nullptr || !mj.Load(*preset, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(bullet->dof(), kTorque);
  const double dt = preset->options.dt;
  double closed_s = 0, plant_s = 0, mujoco_s = 0, least_s = 0;
  for (auto _ : state) {
    const double t0 = ThreadSeconds();
    trajectory.clear();
    benchmark::DoNotOptimize((*sim)->Run(&trajectory).steps);
    const double t1 = ThreadSeconds();
    bullet->Reset(preset->scene.q0, preset->scene.dq0);
    for (std::int64_t k = 0; k < steps; ++k) {
      bullet->Step(static_cast<double>(k) * dt, dt, u, nullptr);
      benchmark::DoNotOptimize(bullet->q().data());
    }
    const double t2 = ThreadSeconds();
    mj.Reset();
    for (std::int64_t k = 0; k < steps; ++k) {
      mj.Step();
      benchmark::DoNotOptimize(mj.data().qpos);
    }
    const double t3 = ThreadSeconds();
    benchmark::DoNotOptimize((*least_sim)->Run(nullptr).steps);
    const double t4 = ThreadSeconds();
    closed_s += t1 - t0;
    plant_s += t2 - t1;
    mujoco_s += t3 - t2;
    least_s += t4 - t3;
  }
  const double n = static_cast<double>(state.iterations()) * static_cast<double>(steps);
  state.counters["plant"] = plant_s / n;  // CPU s per step ("1.05u" = 1.05 µs)
  state.counters["closed_loop"] = closed_s / n;
  state.counters["mujoco"] = mujoco_s / n;
  state.counters["closed_over_plant"] = closed_s / plant_s;  // goal ≤ 1.15
  state.counters["closed_over_mujoco"] = closed_s / mujoco_s;  // goal ≤ 1.2 (stretch 1.0)
  state.counters["mujoco_over_plant"] = mujoco_s / plant_s;
  state.counters["least_loop"] = least_s / n;
  state.counters["least_loop_over_plant"] = least_s / plant_s;
}
BENCHMARK_CAPTURE(BM_StepRatios, paper-arm3, "paper-arm3", "proposed")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);

}  // namespace
}  // namespace armbench::scenes
