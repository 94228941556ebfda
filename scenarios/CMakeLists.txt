# The scenario layer: a Scenario composes a scene, its faults and reference (scenes/) with a law
# (controllers/) and the run options; the presets and their tunings of the laws.
add_library(armbench_scenarios
  fault_presets.cc
  presets.cc
  scenario_params.cc
)
armbench_library_name(armbench_scenarios scenarios)
armbench_include_folder(armbench_scenarios scenarios PUBLIC)
target_link_libraries(armbench_scenarios
  PUBLIC armbench::base armbench::controllers armbench::scenes Eigen3::Eigen absl::status
         absl::statusor
  PRIVATE absl::strings armbench::warnings)
