// The loop must not allocate per step: count global allocations during runs of two lengths.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>

#include "scenes/presets.h"
#include "sim/simulation.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
// Under ASan (make test-sanitize) malloc is ASan's own, and interposing it would hand ASan
// pointers it never allocated: count through its allocation hook instead, which sees every
// allocation (operator new, Eigen's aligned_malloc, calloc, realloc) the same way.
extern "C" int __sanitizer_install_malloc_and_free_hooks(
    void (*malloc_hook)(const volatile void*, std::size_t), void (*free_hook)(const volatile void*));
namespace {
void CountAllocation(const volatile void*, std::size_t) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
}
const int g_hook_installed = __sanitizer_install_malloc_and_free_hooks(CountAllocation, nullptr);
}  // namespace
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
#endif

namespace armbench::sim {
namespace {

long AllocationsOfARun(std::string_view preset, controllers::ControllerKind controller,
                       double duration) {
  auto scenario = scenes::FindPreset(preset);
  EXPECT_TRUE(scenario.ok());
  scenario->controller = controller;
  scenario->options.duration = duration;
  auto sim = Simulation::Create(*scenario);
  EXPECT_TRUE(sim.ok()) << sim.status();
  Trajectory trajectory((*sim)->dof(), (*sim)->expected_samples());  // reserved up front
  const long before = g_allocations.load();
  const RunResult r = (*sim)->Run(&trajectory);
  EXPECT_EQ(r.reason, EndReason::kCompleted);
  return g_allocations.load() - before;
}

TEST(Allocation, TheCounterSeesAllocations) {
  const long before = g_allocations.load();
  auto* v = new Eigen::VectorXd(64);  // operator new and Eigen's aligned malloc: two
  const long after = g_allocations.load();
  delete v;
  EXPECT_GE(after - before, 2);
}

TEST(Allocation, TheClosedLoopDoesNotAllocatePerStep) {
  using controllers::ControllerKind;
  for (auto [preset, controller] :
       {std::pair{"paper-arm3", ControllerKind::kProposed},
        std::pair{"paper-arm3", ControllerKind::kSongHuang},
        std::pair{"paper-arm3", ControllerKind::kComputedTorque},
        std::pair{"paper-mimo2", ControllerKind::kProposed}}) {
    const long short_run = AllocationsOfARun(preset, controller, 0.01);
    const long long_run = AllocationsOfARun(preset, controller, 0.2);  // 20× the steps
    EXPECT_EQ(short_run, long_run) << preset << " " << controllers::ControllerName(controller);
  }
}

}  // namespace
}  // namespace armbench::sim
