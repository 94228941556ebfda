# Physics: Bullet against energy, an independent Lagrangian model and Newton–Euler.
armbench_test(armbench_physics_test
  SOURCES
    arm_dynamics_test.cc
    bullet_arm_test.cc
    urdf_arm_test.cc
  LIBS armbench::scenes PkgConfig::BULLET64)
target_compile_definitions(armbench_physics_test PRIVATE BT_USE_DOUBLE_PRECISION)

armbench_test(armbench_scenes_test
  SOURCES
    expression_test.cc
    fault_chains_test.cc
    fault_kinds_test.cc
    fault_model_test.cc
    mimo_plant_test.cc
    model_catalogue_test.cc
    reference_test.cc
    urdf_scan_test.cc
  LIBS armbench::scenes PkgConfig::MUPARSER PkgConfig::TINYXML)
# The expression runners' differential test reads the fuzzer's corpus (tests/fuzz/corpus/).
target_compile_definitions(armbench_scenes_test PRIVATE ARMBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The muparser pin: a configure with another version of muparser fails, naming both versions;
# the pinned one passes.
foreach(version 2.3.4 2.3.3)
  add_test(NAME scenes.muparser_pin_${version}
           COMMAND ${CMAKE_COMMAND} --fresh -S ${CMAKE_CURRENT_SOURCE_DIR}/muparser_pin
                   -B ${CMAKE_CURRENT_BINARY_DIR}/muparser_pin_${version}
                   -DFAKE_VERSION=${version} -DARMBENCH_SOURCE_DIR=${PROJECT_SOURCE_DIR})
endforeach()
set_tests_properties(scenes.muparser_pin_2.3.4 PROPERTIES
  PASS_REGULAR_EXPRESSION "muparser 2\\.3\\.4 found \\(pkg-config muparser\\), 2\\.3\\.3 required")
set_tests_properties(scenes.muparser_pin_2.3.3 PROPERTIES
  PASS_REGULAR_EXPRESSION "muparser 2\\.3\\.3 accepted")
