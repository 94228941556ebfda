// libFuzzer target: bytes → a v1.SimulateRequest or v1.CompareRequest (protobuf text format;
// a first line "compare" selects CompareRequest) → the server's resolution and validation
// (ApplySets for the request's `set` entries, ResolveScenario, ApplyController, the admission
// limits, sim::Simulation::Create) → a few
// control periods of the closed loop. Every input must end in a clean error or a bounded run:
// ASan/UBSan reports, aborts, hangs (-timeout) and runaway memory (-rss_limit_mb) are findings.
//
//   make fuzz                                   # builds build-fuzz/, runs each target 60 s
//   build-fuzz/tests/fuzz/armbench_request_fuzzer tests/fuzz/corpus/request   # by hand

#include <google/protobuf/text_format.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "armbench/v1/armbench.pb.h"
#include "base/field_path.h"
#include "server/options.h"
#include "server/overrides.h"
#include "server/translate.h"
#include "sim/simulation.h"

namespace {

using armbench::server::ResolvedRun;

// The server's admission with its default limits (Service::MakeJob), so that what the fuzzer
// builds is what a default server would build.
bool Admitted(const armbench::scenes::Scenario& s) {
  static const armbench::server::ServerOptions limits;
  if (s.scene.kind == armbench::scenes::SceneKind::kArm &&
      static_cast<int>(s.scene.arm.links.size()) > limits.max_joints) {
    return false;
  }
  const auto& o = s.options;
  if (std::isfinite(o.duration) && o.duration > limits.max_duration) return false;
  const double steps = o.duration / o.dt;
  return !(std::isfinite(steps) && o.dt > 0 && steps > static_cast<double>(limits.max_steps));
}

// Builds the run and steps it a little: `cancelled` is polled every 8 physics steps, and asks
// to stop at its fourth poll.
void BuildAndStep(const armbench::scenes::Scenario& scenario) {
  if (!Admitted(scenario)) return;
  auto simulation = armbench::sim::Simulation::Create(scenario);
  if (!simulation.ok()) return;
  int polls = 0;
  armbench::sim::Trajectory samples(**simulation);
  (void)(*simulation)->Run(&samples, [&polls] { return ++polls > 3; }, /*poll_steps=*/8);
}

template <class Request>
absl::StatusOr<ResolvedRun> Resolve(const Request& r) {
  return armbench::server::ResolveScenario(r.preset(), r.scene(), r.faults(), r.reference(),
                                           r.options());
}

void Simulate(armbench::v1::SimulateRequest& request) {
  if (!armbench::server::ApplySets(&request).ok()) return;  // as Service::Simulate
  auto run = Resolve(request);
  if (!run.ok()) return;
  const auto path = armbench::base::FieldPath().Field("controller");
  if (!armbench::server::ApplyController(request.controller(), path, &run->scenario).ok()) return;
  BuildAndStep(run->scenario);
}

void Compare(armbench::v1::CompareRequest& request) {
  static const armbench::server::ServerOptions limits;
  if (!armbench::server::ApplySets(&request).ok()) return;  // as Service::Compare
  if (request.runs_size() == 0 || request.runs_size() > limits.max_compare_runs) return;
  auto base = Resolve(request);
  if (!base.ok()) return;
  for (const armbench::v1::ComparedRun& compared : request.runs()) {
    if (!armbench::server::HasController(compared.controller())) return;
    ResolvedRun run = *base;
    const auto path = armbench::base::FieldPath().Field("runs").Index(0).Field("controller");
    if (!armbench::server::ApplyController(compared.controller(), path, &run.scenario).ok()) {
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
