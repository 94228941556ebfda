# The standard health protocol's messages for the tests' client (Debian ships no health.proto).
set(HEALTH_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto)
set(HEALTH_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(HEALTH_GENERATED
  ${HEALTH_OUT}/grpc/health/v1/health.pb.cc ${HEALTH_OUT}/grpc/health/v1/health.pb.h
  ${HEALTH_OUT}/grpc/health/v1/health.grpc.pb.cc ${HEALTH_OUT}/grpc/health/v1/health.grpc.pb.h)
add_custom_command(
  OUTPUT ${HEALTH_GENERATED}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${HEALTH_OUT}
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${HEALTH_OUT}
          --grpc_out=${HEALTH_OUT}
          --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin> ${HEALTH_PROTO}
  DEPENDS ${HEALTH_PROTO} protobuf::protoc gRPC::grpc_cpp_plugin
  VERBATIM)
add_library(armbench_test_health_proto STATIC ${HEALTH_GENERATED})
target_include_directories(armbench_test_health_proto SYSTEM PUBLIC ${HEALTH_OUT})
target_link_libraries(armbench_test_health_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

armbench_test(armbench_server_test SERIAL
  SOURCES
    call_registry_test.cc
    chunk_sink_test.cc
    control_call_test.cc
    dashboard_listener_test.cc
    flags_doc_test.cc
    listen_address_test.cc
    options_test.cc
    remote_controller_test.cc
    request_limits_test.cc
    run_header_test.cc
    server_test.cc
    service_call_test.cc
    service_test.cc
    stability_call_test.cc
    status_test.cc
    store_calls_test.cc
    stream_queue_test.cc
    sweep_call_test.cc
    thread_bound_test.cc
    tls_test.cc
    urdf_intake_test.cc
    worker_pool_test.cc
  LIBS armbench::server armbench_test_health_proto PkgConfig::HTTPLIB)
# The translation units share helper names in anonymous namespaces.
set_target_properties(armbench_server_test PROPERTIES UNITY_BUILD OFF)
target_compile_definitions(armbench_server_test PRIVATE
  ARMBENCH_SERVER_BINARY="$<TARGET_FILE:armbench-server>"
  ARMBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(armbench_server_test armbench-server)
