armbench_test(armbench_config_test
  SOURCES
    controller_proto_test.cc
    fault_proto_test.cc
    overrides_test.cc
    pem_file_test.cc
    request_parsing_test.cc
    scenario_file_test.cc
    translate_test.cc
    urdf_models_test.cc
  LIBS armbench::config)
# The translation units share helper names in anonymous namespaces.
set_target_properties(armbench_config_test PROPERTIES UNITY_BUILD OFF)

# docs/scenarios.md's field reference is the proto's (its comments, by field path).
add_test(NAME config.scenario_fields_doc
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scenario_fields_doc.py
          ${ARMBENCH_PROTO_DESCRIPTOR_SET} ${PROJECT_SOURCE_DIR}/docs/scenarios.md)
