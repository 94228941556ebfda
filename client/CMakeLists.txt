# The armbench CLI, in three layers: its testable pieces (armbench::client_core: the connection,
# the stream runner, requests, summaries, studies, suites), the figures (armbench::figures,
# client/figures/), and the commands (armbench::client: a file per command), which the
# `armbench` executable dispatches to.
add_library(armbench_client_core STATIC
  client_provenance.cc
  connection.cc
  exit_code.cc
  interrupt.cc
  manifest.cc
  point_request.cc
  preset_catalog.cc
  progress.cc
  request.cc
  runner.cc
  stability.cc
  stored_runs.cc
  stream_check.cc
  study_axes.cc
  study_output.cc
  study_runner.cc
  study_spec.cc
  suite.cc
  summary.cc
  table.cc
  trajectory_csv.cc
  trajectory_mat.cc
)
armbench_library_name(armbench_client_core client_core)
armbench_include_folder(armbench_client_core client PUBLIC)
target_link_libraries(armbench_client_core
  PUBLIC armbench::config armbench::proto armbench::store yaml-cpp absl::status absl::statusor
         absl::strings absl::str_format
  PRIVATE armbench_in_process spdlog::spdlog PkgConfig::MUPARSER PkgConfig::MATIO
          armbench::warnings)

# The in-process server (no --server) and `armbench dashboard`'s web server are the one piece of
# the CLI that sees server/: it alone links armbench::server, so the rest of client/ cannot
# include a server/ header.
add_library(armbench_in_process STATIC in_process_dashboard.cc in_process_server.cc)
armbench_library_name(armbench_in_process in_process)
armbench_include_folder(armbench_in_process client PUBLIC)
target_link_libraries(armbench_in_process
  PUBLIC armbench::proto absl::statusor
  PRIVATE armbench::server spdlog::spdlog armbench::warnings)

add_subdirectory(figures)

add_library(armbench_client_lib STATIC
  bench_command.cc
  bench_summary.cc
  command.cc
  compare_command.cc
  connection_flags.cc
  dashboard_command.cc
  decimation_warning.cc
  list_command.cc
  output_options.cc
  request_flags.cc
  run_command.cc
  show_command.cc
  history_command.cc
  show_run_command.cc
  stability_command.cc
  stream_ending.cc
  study_command.cc
)
armbench_library_name(armbench_client_lib client)
target_link_libraries(armbench_client_lib
  PUBLIC armbench::client_core armbench::figures CLI11::CLI11
  PRIVATE armbench::base armbench_in_process armbench::warnings)

add_executable(armbench main.cc)
# armbench::store: --version's text (store/build_info.h).
target_link_libraries(armbench PRIVATE armbench::client armbench::store CLI11::CLI11
                                       armbench::warnings)
install(TARGETS armbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
add_subdirectory(python)
