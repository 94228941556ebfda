// libFuzzer target: bytes → a v1.SimulateRequest or v1.CompareRequest (protobuf text format;
// a first line "compare" selects CompareRequest) → the server's resolution and validation
// (the request's size bounds, its `set` entries applied and bounded again, ResolveScenario,
// ApplyController, the run's cost limits, sim::Simulation::Create) → a few
// control periods of the closed loop. Every input must end in a clean error or a bounded run:
// ASan/UBSan reports, aborts, hangs (-timeout) and runaway memory (-rss_limit_mb) are findings.
//
//   make fuzz                                   # builds build-sanitize/, runs each target 60 s
//   build-sanitize/tests/fuzz/armbench_request_fuzzer tests/fuzz/corpus/request   # by hand

#include <google/protobuf/text_format.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "armbench/v1/armbench.pb.h"
#include "base/field_path.h"
#include "config/overrides.h"
#include "config/translate.h"
#include "server/options.h"
#include "server/request_limits.h"
#include "sim/simulation.h"

namespace {

using armbench::config::ResolvedRun;

// A default server's options and the request limits they imply: the fuzzer applies the
// server's own checks (server/request_limits.h), not a copy of them, so what it builds is what a
// default server would admit and build.
const armbench::server::ServerOptions& DefaultOptions() {
  static const armbench::server::ServerOptions options;
  return options;
}
const armbench::server::RequestLimits& DefaultLimits() {
  static const auto limits = armbench::server::RequestLimits::FromOptions(DefaultOptions());
  return limits;
}

// Builds the run and steps it a little: `cancelled` is polled every 8 physics steps, and asks
// to stop at its fourth poll. The pre-run check of ρ, which grows with the run's length (up to
// the server's 10^9 steps, tens of seconds), is cancelled at its 17th poll (~130k ticks), as the
// server's is when its client goes away.
void BuildAndStep(const armbench::scenarios::Scenario& scenario) {
  if (!armbench::server::CheckRunCost(scenario, DefaultOptions()).ok()) return;
  int check_polls = 0;
  auto simulation = armbench::sim::Simulation::Create(
      scenario, armbench::base::FieldPath().Field("controller"),
      [&check_polls] { return ++check_polls > 16; });
  if (!simulation.ok()) return;
  int polls = 0;
  armbench::sim::Trajectory samples(**simulation);
  (void)(*simulation)->Run(&samples, [&polls] { return ++polls > 3; }, /*poll_steps=*/8);
}

template <class Request>
absl::StatusOr<ResolvedRun> Resolve(const Request& r) {
  if constexpr (requires { r.params(); }) {  // (a Simulate's named parameters)
    return armbench::config::ResolveScenario(r.preset(), r.scene(), r.faults(), r.reference(),
                                              r.options(), r.params(), r.bindings());
  } else {
    return armbench::config::ResolveScenario(r.preset(), r.scene(), r.faults(), r.reference(),
                                              r.options());
  }
}

void Simulate(const armbench::v1::SimulateRequest& given) {
  armbench::v1::SimulateRequest scratch;  // as Service::Simulate: bounded, `set` applied, bounded
  auto with_sets = armbench::server::WithSetsApplied(given, DefaultLimits(), &scratch);
  if (!with_sets.ok()) return;
  const armbench::v1::SimulateRequest& request = **with_sets;
  auto run = Resolve(request);
  if (!run.ok()) return;
  const auto path = armbench::base::FieldPath().Field("controller");
  if (!armbench::config::ApplyController(request.controller(), path, &run->scenario).ok()) return;
  BuildAndStep(run->scenario);
}

void Compare(const armbench::v1::CompareRequest& given) {
  armbench::v1::CompareRequest scratch;  // as Service::Compare
  auto with_sets = armbench::server::WithSetsApplied(given, DefaultLimits(), &scratch);
  if (!with_sets.ok()) return;
  const armbench::v1::CompareRequest& request = **with_sets;
  if (request.runs_size() == 0) return;
  auto base = Resolve(request);
  if (!base.ok()) return;
  for (const armbench::v1::ComparedRun& compared : request.runs()) {
    if (!armbench::config::HasController(compared.controller())) return;
    ResolvedRun run = *base;
    const auto path = armbench::base::FieldPath().Field("runs").Index(0).Field("controller");
    if (!armbench::config::ApplyController(compared.controller(), path, &run.scenario).ok()) {
      return;
    }
    BuildAndStep(run.scenario);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  google::protobuf::TextFormat::Parser parser;
  parser.AllowPartialMessage(true);
  if (text.substr(0, 8) == "compare\n") {
    armbench::v1::CompareRequest request;
    if (parser.ParseFromString(std::string(text.substr(8)), &request)) Compare(request);
  } else {
    armbench::v1::SimulateRequest request;
    if (parser.ParseFromString(std::string(text), &request)) Simulate(request);
  }
  return 0;
}
