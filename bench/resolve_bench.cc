// What resolving a request costs the server before a run is built (ApplySets, then
// ResolveScenario: the preset, the overrides, the params and bindings), per run of a study:
// paper-arm3 with its fault moved by its parameter (`params.t_fault=7`, six bound fields
// recomputed through the request's tree) against the same move as six `set` entries on the
// preset with its bindings dropped. Both sides interleaved in every iteration, so that their
// ratio comes from one run on one machine state.
#include <benchmark/benchmark.h>

#include <chrono>
#include <string>

#include "armbench/v1/armbench.pb.h"
#include "config/overrides.h"
#include "config/translate.h"
#include "scenarios/presets.h"

namespace armbench::config {
namespace {

absl::Status Resolve(v1::SimulateRequest r) {
  if (absl::Status s = ApplySets(&r); !s.ok()) return s;
  return ResolveScenario(r.preset(), r.scene(), r.faults(), r.reference(), r.options(),
                         r.params(), r.bindings())
      .status();
}

void BM_ResolveRequest(benchmark::State& state) {
  v1::SimulateRequest by_parameter;
  by_parameter.set_preset("paper-arm3");
  by_parameter.add_set("params.t_fault=7");
  v1::SimulateRequest by_fields;
  by_fields.set_preset("paper-arm3");
  const scenarios::Scenario preset = *scenarios::FindPreset("paper-arm3");
  for (const auto& [path, expression] : preset.bindings) {
    (*by_fields.mutable_bindings())[path] = "";  // dropped: the fields are set directly
    by_fields.add_set(path + "=7");
  }
  double parameter_s = 0, fields_s = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const absl::Status a = Resolve(by_parameter);
    const auto t1 = std::chrono::steady_clock::now();
    const absl::Status b = Resolve(by_fields);
    const auto t2 = std::chrono::steady_clock::now();
    if (!a.ok() || !b.ok()) {
      state.SkipWithError(std::string((a.ok() ? b : a).message()).c_str());
      return;
    }
    parameter_s += std::chrono::duration<double>(t1 - t0).count();
    fields_s += std::chrono::duration<double>(t2 - t1).count();
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["by_parameter_us"] = 1e6 * parameter_s / n;
  state.counters["by_six_sets_us"] = 1e6 * fields_s / n;
  state.counters["ratio"] = parameter_s / fields_s;
}
BENCHMARK(BM_ResolveRequest)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace armbench::config
