// ns per physics step of the paper-arm3 arm: BulletArm::Step (the multibody stepped directly)
// against the same multibody stepped by btMultiBodyDynamicsWorld::stepSimulation(dt, 0); and
// BulletArm::Step per joint count: 3 (paper-arm3), 6 (ur5-faults) and 7 (panda7-faults) DOF.

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <benchmark/benchmark.h>

#include <memory>

#include "scenarios/presets.h"
#include "scenes/bullet_arm.h"
#include "scenes/urdf_arm.h"

namespace armbench::scenes {
namespace {

constexpr double kTorque = 0.5;  // [N·m] on every joint: the arm swings, bounded, under gravity

std::unique_ptr<BulletArm> PresetArm(benchmark::State& state, scenarios::Scenario& scenario,
                                     const char* name) {
  auto preset = scenarios::FindPreset(name);
  if (!preset.ok()) {
    state.SkipWithError(preset.status().ToString().c_str());
    return nullptr;
  }
  scenario = *std::move(preset);
  auto chain = BuildChain(scenario.scene.arm);
  if (!chain.ok()) {
    state.SkipWithError(chain.status().ToString().c_str());
    return nullptr;
  }
  auto arm = BulletArm::Create(*chain);
  if (!arm.ok()) {
    state.SkipWithError(arm.status().ToString().c_str());
    return nullptr;
  }
  (*arm)->Reset(scenario.scene.q0, scenario.scene.dq0);
  return *std::move(arm);
}

std::unique_ptr<BulletArm> PaperArm(benchmark::State& state, scenarios::Scenario& scenario) {
  return PresetArm(state, scenario, "paper-arm3");
}

void BM_PlantStep(benchmark::State& state, const char* preset) {
  scenarios::Scenario scenario;
  auto arm = PresetArm(state, scenario, preset);
  if (arm == nullptr) return;
  const double dt = scenario.options.dt;
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(arm->dof(), kTorque);
  double t = 0.0;
  for (auto _ : state) {
    arm->Step(t, dt, u, nullptr);
    t += dt;
    benchmark::DoNotOptimize(arm->q().data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_PlantStep, paper-arm3, "paper-arm3");
BENCHMARK_CAPTURE(BM_PlantStep, ur5-faults, "ur5-faults");
BENCHMARK_CAPTURE(BM_PlantStep, panda7-faults, "panda7-faults");

void BM_WorldStep(benchmark::State& state) {
  scenarios::Scenario scenario;
  auto arm = PaperArm(state, scenario);
  if (arm == nullptr) return;
  const double dt = scenario.options.dt;
  const btVector3 g(scenario.scene.arm.gravity.x(), scenario.scene.arm.gravity.y(),
                    scenario.scene.arm.gravity.z());
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(g);
  btMultiBody& body = arm->multibody();
  world.addMultiBody(&body);
  const int n = arm->dof();
  for (auto _ : state) {
    for (int i = 0; i < n; ++i) body.addJointTorque(i, kTorque);  // cleared by every step
    world.stepSimulation(dt, 0);
    benchmark::DoNotOptimize(body.getJointPos(0));
  }
  world.removeMultiBody(&body);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_WorldStep)->Name("BM_WorldStep/paper-arm3");

}  // namespace
}  // namespace armbench::scenes
