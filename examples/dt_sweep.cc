// The same preset and controller at several physics steps: where the Nussbaum gain
// exp(0.07ζ²) makes the discrete loop stiff, the outcome depends on dt. Prints one row per dt.
//   armbench_dt_sweep [preset] [controller] [dt ...]
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "scenes/presets.h"
#include "sim/simulation.h"

int main(int argc, char** argv) {
  const std::string preset = argc > 1 ? argv[1] : "paper-arm3";
  const std::string controller = argc > 2 ? argv[2] : "proposed";
  std::vector<double> steps;
  for (int i = 3; i < argc; ++i) steps.push_back(std::strtod(argv[i], nullptr));
  if (steps.empty()) steps = {1e-4, 5e-5, 2e-5, 1e-5};

  auto scenario = armbench::scenes::FindPreset(preset);
  auto tuned = armbench::controllers::TunedController(controller, preset);
  if (!scenario.ok() || !tuned.ok()) {
    const auto& status = scenario.ok() ? tuned.status() : scenario.status();
    std::fprintf(stderr, "%s\n", std::string(status.message()).c_str());
    return 2;
  }
  scenario->controller = *tuned;
  std::printf("%-10s %-10s %12s %12s %12s %12s %10s  %s\n", "dt", "end", "t_end", "max_zeta",
              "e_tail", "rms_post", "wall_s", "detail");
  for (double dt : steps) {
    scenario->options.dt = dt;
    auto sim = armbench::sim::Simulation::Create(*scenario);
    if (!sim.ok()) {
      std::fprintf(stderr, "%s\n", std::string(sim.status().message()).c_str());
      return 2;
    }
    const armbench::sim::RunResult r = (*sim)->Run(nullptr);
    const auto show = [](const std::optional<double>& v) { return v ? *v : -1.0; };
    std::printf("%-10g %-10s %12.6g %12.6g %12.6g %12.6g %10.3f  %s\n", dt,
                std::string(armbench::sim::EndReasonName(r.reason)).c_str(), r.end_time,
                show(r.metrics.max_zeta), show(r.metrics.max_abs_e_tail),
                show(r.metrics.rms_e_post_fault), r.wall_time_s, r.detail.c_str());
  }
  return 0;
}
