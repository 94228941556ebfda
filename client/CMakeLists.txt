# The armbench CLI: a library of its testable pieces and the `armbench` executable.
add_library(armbench_client_lib STATIC
  commands.cc
  connection.cc
  exit_code.cc
  interrupt.cc
  manifest.cc
  plots.cc
  point_request.cc
  progress.cc
  request.cc
  runner.cc
  study_command.cc
  study_output.cc
  study_random.cc
  study_runner.cc
  study_spec.cc
  stability.cc
  stream_check.cc
  suite.cc
  summary.cc
  table.cc
  trajectory_csv.cc
)
add_library(armbench::client ALIAS armbench_client_lib)
armbench_include_folder(armbench_client_lib client PUBLIC)
target_link_libraries(armbench_client_lib
  PUBLIC armbench::config armbench::proto yaml-cpp absl::status absl::statusor absl::strings
         absl::str_format
  PRIVATE armbench_in_process spdlog::spdlog PkgConfig::MUPARSER armbench::warnings)

# The in-process server (no --server) is the one piece of the CLI that sees server/: it alone
# links armbench::server, so the rest of client/ cannot include a server/ header.
add_library(armbench_in_process STATIC in_process_server.cc)
armbench_include_folder(armbench_in_process client PUBLIC)
target_link_libraries(armbench_in_process
  PUBLIC armbench::proto absl::statusor
  PRIVATE armbench::server spdlog::spdlog armbench::warnings)

add_executable(armbench main.cc)
target_link_libraries(armbench PRIVATE armbench::client CLI11::CLI11 armbench::warnings)
target_compile_definitions(armbench PRIVATE ARMBENCH_VERSION="${PROJECT_VERSION}")
