# armbench_server: proto ↔ scenario translation, the service, admission, streaming, shutdown.
add_library(armbench_server
  call_registry.cc
  chunk_sink.cc
  connection_quota.cc
  controller_proto.cc
  control_call.cc
  listen_address.cc
  options.cc
  overrides.cc
  remote_controller.cc
  request_limits.cc
  request_parsing.cc
  run_header.cc
  scenario_file.cc
  server.cc
  service.cc
  stability_call.cc
  status.cc
  streaming.cc
  sweep_call.cc
  tls.cc
  translate.cc
  urdf_models.cc
  worker_pool.cc
)
add_library(armbench::server ALIAS armbench_server)
target_include_directories(armbench_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(armbench_server
  PUBLIC armbench::sim armbench::proto gRPC::grpc++ absl::status absl::statusor yaml-cpp
  PRIVATE gRPC::grpc++_reflection spdlog::spdlog absl::strings absl::str_format absl::cleanup
          armbench::warnings)
target_compile_definitions(armbench_server PRIVATE ARMBENCH_VERSION="${PROJECT_VERSION}")

add_executable(armbench-server main.cc)
target_link_libraries(armbench-server PRIVATE armbench::server CLI11::CLI11 spdlog::spdlog
                                              armbench::warnings)
