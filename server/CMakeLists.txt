# armbench_server: the service, request limits, admission, streaming, shutdown (the request's
# forms and their translation are config/'s).
add_library(armbench_server
  call_deps.cc
  call_registry.cc
  chunk_sink.cc
  compare_call.cc
  connection_quota.cc
  control_call.cc
  flags.cc
  dashboard_listener.cc
  list_calls.cc
  listen_address.cc
  options.cc
  remote_controller.cc
  request_limits.cc
  run_builder.cc
  run_header.cc
  run_stream.cc
  server.cc
  service.cc
  simulate_call.cc
  stability_call.cc
  status.cc
  store_calls.cc
  sweep_call.cc
  tls.cc
  worker_pool.cc
)
armbench_library_name(armbench_server server)
armbench_include_folder(armbench_server server PUBLIC)
target_link_libraries(armbench_server
  PUBLIC armbench::config armbench::sim armbench::proto armbench::store armbench::dashboard
         gRPC::grpc++ absl::status absl::statusor CLI11::CLI11
  PRIVATE gRPC::grpc++_reflection spdlog::spdlog absl::strings absl::str_format absl::cleanup
          armbench::warnings)
target_compile_definitions(armbench_server PRIVATE ARMBENCH_VERSION="${PROJECT_VERSION}")

add_executable(armbench-server main.cc)
target_link_libraries(armbench-server PRIVATE armbench::server CLI11::CLI11 spdlog::spdlog
                                              armbench::warnings)
install(TARGETS armbench-server RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
