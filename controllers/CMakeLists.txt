add_library(armbench_controllers
  core_function.cc
  nussbaum.cc
  open_loop.cc
  pd.cc
  proposed.cc
  proposed_known.cc
  registry.cc
  sliding_mode.cc
)
armbench_library_name(armbench_controllers controllers)
armbench_include_folder(armbench_controllers controllers PUBLIC)
target_link_libraries(armbench_controllers
  PUBLIC armbench::base Eigen3::Eigen absl::status absl::statusor absl::strings
  PRIVATE armbench::warnings)
set_target_properties(armbench_controllers PROPERTIES UNITY_BUILD ON)
