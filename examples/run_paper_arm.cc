// Runs the paper's arm study (Section V-B) with the proposed law and the two known-direction
// laws, and prints their metrics side by side. The armbench CLI does this and more; this is the
// smallest use of the sim library.
//   armbench_example [PRESET [DURATION]]   (DURATION [s]: a shorter run than the preset's)
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "scenarios/presets.h"
#include "sim/simulation.h"

int main(int argc, char** argv) {
  const std::string preset = argc > 1 ? argv[1] : "paper-arm3";
  auto scenario = armbench::scenarios::FindPreset(preset);
  if (!scenario.ok()) {
    std::fprintf(stderr, "%s\n", std::string(scenario.status().message()).c_str());
    return 2;
  }
  if (argc > 2) {
    char* end = nullptr;
    scenario->options.duration = std::strtod(argv[2], &end);
    if (*end != '\0' || !(scenario->options.duration > 0)) {
      std::fprintf(stderr, "DURATION: must be a number of seconds > 0, got '%s'\n", argv[2]);
      return 2;
    }
  }
  // The laws the paper compares (registry names).
  const char* laws[] = {"proposed", "proposed_known", "song_huang"};
  std::vector<armbench::sim::RunResult> results;
  for (const char* law : laws) {
    scenario->controller = *armbench::scenarios::TunedController(law, preset);
    auto sim = armbench::sim::Simulation::Create(*scenario);
    if (!sim.ok()) {
      std::fprintf(stderr, "%s\n", std::string(sim.status().message()).c_str());
      return 2;
    }
    results.push_back((*sim)->Run(nullptr));
  }
  std::printf("%s: %s\n\n%-20s", preset.c_str(), scenario->description.c_str(), "metric");
  for (const char* law : laws) std::printf(" %16s", law);
  std::printf("\n%-20s", "end");
  for (const auto& r : results) {
    std::printf(" %16s", std::string(armbench::sim::EndReasonName(r.reason)).c_str());
  }
  // The proposed law's metrics name every row: the others' adaptive states are a subset of its.
  for (const auto& [name, unused] : results.front().metrics.Named()) {
    std::printf("\n%-20s", std::string(name).c_str());
    for (const auto& r : results) {
      const auto value = r.metrics.Find(name);
      if (value) {
        std::printf(" %16.6g", *value);
      } else {
        std::printf(" %16s", "-");
      }
    }
  }
  std::printf("\n");
  for (const auto& r : results) {
    if (!r.detail.empty()) std::printf("note: %s\n", r.detail.c_str());
  }
  return 0;
}
