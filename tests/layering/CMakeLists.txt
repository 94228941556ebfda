# The layering (ARMBENCH_LAYERS in the top CMakeLists.txt; docs/design.md): no #include of the
# tree reaches above its file's layer, the check fails on planted ones, and the build itself
# cannot compile one.
add_test(NAME layering.no_upward_include
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME layering.check_fails_on_planted_includes
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_layers_test.py
                 ${PROJECT_SOURCE_DIR})

# A file compiled with scenes/' include path, including sim/simulation.h: the compiler must not
# find it (built by the test only; the compile is the check).
add_library(armbench_layering_probe OBJECT EXCLUDE_FROM_ALL scenes_includes_sim.cc)
target_link_libraries(armbench_layering_probe PRIVATE armbench::scenes)
add_test(NAME layering.upward_include_does_not_compile
         COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target armbench_layering_probe)
set_tests_properties(layering.upward_include_does_not_compile PROPERTIES
  PASS_REGULAR_EXPRESSION "sim/simulation\\.h('? file not found|: No such file or directory)"
  TIMEOUT 120)
