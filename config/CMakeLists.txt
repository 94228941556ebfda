# armbench_config: what a request says, in every form the server and the CLI read it in: YAML
# scenario files ↔ proto (through protobuf's JSON mapping), `set`/--set overrides, requests parsed
# with field-named errors (UTF-8), proto ↔ Scenario translation, PEM files named by their flag.
add_library(armbench_config
  controller_proto.cc
  fault_proto.cc
  overrides.cc
  pem_file.cc
  request_parsing.cc
  scenario_file.cc
  translate.cc
  urdf_models.cc
)
armbench_library_name(armbench_config config)
armbench_include_folder(armbench_config config PUBLIC)
target_link_libraries(armbench_config
  PUBLIC armbench::sim armbench::scenarios armbench::proto yaml-cpp absl::status absl::statusor
  PRIVATE absl::strings nlohmann_json::nlohmann_json armbench::warnings)
