// The loop must not allocate per step: count global allocations during runs of two lengths.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>

#include "scenarios/presets.h"
#include "sim/simulation.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

#if defined(ARMBENCH_SANITIZE) || defined(__SANITIZE_ADDRESS__)
// Under ASan (make test-sanitize) malloc is ASan's own: interposing it would hand ASan pointers
// it never allocated (clang's runtime fails its start-up check), and its allocation hook is not
// called for every allocation in GCC 12's runtime. The counting tests skip there; make test runs them.
constexpr bool kCounting = false;
#else
// Interpose glibc's allocator: counts operator new, Eigen's aligned_malloc and everything else.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
}
constexpr bool kCounting = true;
#endif

namespace armbench::sim {
namespace {

// The allocations of a run of `preset` under its tuning of `row`'s law; −1 when the law refuses
// the preset's plant (a model-based law on a plant without a model).
long AllocationsOfARun(std::string_view preset, const controllers::ControllerRow& row,
                       double duration) {
  auto scenario = scenarios::FindPreset(preset);
  EXPECT_TRUE(scenario.ok());
  scenario->controller = {row.name, scenarios::Tuning(row, preset)};
  scenario->options.duration = duration;
  auto sim = Simulation::Create(*scenario);
  if (!sim.ok()) {
    EXPECT_NE(sim.status().message().find(": needs"), std::string::npos) << sim.status();
    return -1;
  }
  Trajectory trajectory(**sim);  // reserved up front
  const long before = g_allocations.load();
  const RunResult r = (*sim)->Run(&trajectory);
  EXPECT_EQ(r.reason, EndReason::kCompleted);
  return g_allocations.load() - before;
}

TEST(Allocation, TheCounterSeesAllocations) {
  if (!kCounting) GTEST_SKIP() << "allocation counting needs the uninstrumented malloc";
  const long before = g_allocations.load();
  auto* v = new Eigen::VectorXd(64);  // operator new and Eigen's aligned malloc: two
  const long after = g_allocations.load();
  delete v;
  EXPECT_GE(after - before, 2);
}

TEST(Allocation, TheClosedLoopDoesNotAllocatePerStep) {
  if (!kCounting) GTEST_SKIP() << "allocation counting needs the uninstrumented malloc";
  int runs = 0;
  for (const char* preset : {"paper-arm3", "paper-mimo2"}) {
    for (const controllers::ControllerRow& row : controllers::Controllers()) {
      const long short_run = AllocationsOfARun(preset, row, 0.01);
      const long long_run = AllocationsOfARun(preset, row, 0.2);  // 20× the steps
      EXPECT_EQ(short_run, long_run) << preset << " " << row.name;
      if (short_run >= 0) ++runs;
    }
  }
  EXPECT_GT(runs, static_cast<int>(controllers::Controllers().size()));  // all on the arm
}

// Every stage kind active (from t = 0, or inside the long run's window): no allocation either.
TEST(Allocation, TheFaultStagesDoNotAllocatePerStep) {
  if (!kCounting) GTEST_SKIP() << "allocation counting needs the uninstrumented malloc";
  const auto allocations = [](double duration) {
    auto scenario = scenarios::FindPreset("paper-arm3");
    EXPECT_TRUE(scenario.ok());
    auto pd = scenarios::TunedController("pd", "paper-arm3");
    EXPECT_TRUE(pd.ok());
    scenario->controller = *pd;
    scenario->options.duration = duration;
    using scenes::SensedSignal;
    const double forever = scenes::kForever;
    scenario->faults.saturation_limits = {200.0};
    scenario->faults.actuator_faults = {
        {"delay", 1, SensedSignal::kQ, 0, forever, {1e-3}},
        {"dead_zone", 2, SensedSignal::kQ, 0, forever, {0.01}},
        {"lag", 3, SensedSignal::kQ, 0, forever, {0.01}},
        {"rate_limit", 1, SensedSignal::kQ, 0, forever, {1e4}},
        {"lock", 2, SensedSignal::kQ, 0.005, 0.008, {std::nan("")}},
        {"float", 3, SensedSignal::kQ, 0.005, 0.006, {}},
        {"hard_over", 1, SensedSignal::kQ, 0.006, 0.0061, {1.0}}};
    scenario->faults.sensor_faults = {
        {"bias", 1, SensedSignal::kQ, 0, forever, {0.001}},
        {"drift", 2, SensedSignal::kDq, 0, forever, {0.01}},
        {"noise", 3, SensedSignal::kQ, 0, forever, {1e-4, 3}},
        {"quantization", 1, SensedSignal::kQ, 0, forever, {1e5}},
        {"frozen", 2, SensedSignal::kQ, 0.005, 0.006, {}},
        {"dropout", 3, SensedSignal::kDq, 0, forever, {0.1, 4}}};
    auto sim = Simulation::Create(*scenario);
    EXPECT_TRUE(sim.ok()) << sim.status();
    Trajectory trajectory(**sim);
    const long before = g_allocations.load();
    const RunResult r = (*sim)->Run(&trajectory);
    EXPECT_EQ(r.reason, EndReason::kCompleted) << r.detail;
    return g_allocations.load() - before;
  };
  EXPECT_EQ(allocations(0.01), allocations(0.2));
}

// A payload event rebuilds the last link between two steps without allocating: a run with two
// events (attach, then a heavier one) allocates what the same run without them does.
TEST(Allocation, APayloadEventDoesNotAllocate) {
  if (!kCounting) GTEST_SKIP() << "allocation counting needs the uninstrumented malloc";
  auto scenario = scenarios::FindPreset("paper-arm3");
  ASSERT_TRUE(scenario.ok());
  scenario->options.duration = 0.02;
  const auto allocations = [](const scenarios::Scenario& s) {
    auto sim = Simulation::Create(s);
    EXPECT_TRUE(sim.ok()) << sim.status();
    Trajectory trajectory(**sim);
    const long before = g_allocations.load();
    EXPECT_EQ((*sim)->Run(&trajectory).reason, EndReason::kCompleted);
    return g_allocations.load() - before;
  };
  const long without = allocations(*scenario);
  scenes::PayloadSpec payload{.t = 0.005, .mass = 1.0, .com = Eigen::Vector3d(1.0, 0.0, 0.0),
                              .inertia = Eigen::Matrix3d::Identity() * 0.004};
  scenario->scene.payloads = {payload};
  payload.t = 0.01;
  payload.mass = 2.0;
  scenario->scene.payloads.push_back(payload);
  EXPECT_EQ(allocations(*scenario), without);
}

}  // namespace
}  // namespace armbench::sim
