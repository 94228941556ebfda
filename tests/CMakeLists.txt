include(GoogleTest)

# Every test that runs the CLI's in-process server stores into its default results store,
# $XDG_DATA_HOME/armbench/results.db: here, never the real home.
set(ARMBENCH_TEST_DATA_HOME "XDG_DATA_HOME=${PROJECT_BINARY_DIR}/tests/data-home")

# One test executable per layer; one *_test.cc per source file.
# SERIAL: the executable holds tests whose outcome depends on timing (stall and tick timeouts,
# slow readers): they run alone, never beside another test's load.
function(armbench_test name)
  cmake_parse_arguments(T "SERIAL" "" "SOURCES;LIBS" ${ARGN})
  set(serial FALSE)
  if(T_SERIAL)
    set(serial TRUE)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main GTest::gmock armbench::warnings)
  # "tests/<layer>/…" helpers; tests/layering/check_layers.py keeps each layer's tests to their
  # layer and below.
  armbench_include_folder(${name} tests PRIVATE)
  set_target_properties(${name} PROPERTIES UNITY_BUILD ON)
  if(ARMBENCH_SANITIZE)
    # The sanitizer pass runs each executable whole, in three shards (GoogleTest's own
    # sharding), not one process per test: under ASan a process costs about 0.3 s to start and
    # to leak-check at exit, paid 550 times. Three shards keep ctest -j2's two lanes even (the
    # client and paper tests take minutes each). The build does not run the binaries to list
    # them.
    foreach(shard 0 1 2)
      add_test(NAME ${name}.shard${shard} COMMAND ${name})
      set_tests_properties(${name}.shard${shard} PROPERTIES
        ENVIRONMENT "GTEST_TOTAL_SHARDS=3;GTEST_SHARD_INDEX=${shard};${ARMBENCH_TEST_DATA_HOME}"
        TIMEOUT 1500 RUN_SERIAL ${serial})
    endforeach()
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                         PROPERTIES ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME}" RUN_SERIAL ${serial})
  endif()
endfunction()

add_subdirectory(base)
add_subdirectory(controllers)
add_subdirectory(scenes)
add_subdirectory(scenarios)
add_subdirectory(sim)
if(TARGET armbench::store)
  add_subdirectory(store)
endif()
if(TARGET armbench::dashboard)
  add_subdirectory(dashboard)
endif()
if(TARGET armbench::server)
  add_subdirectory(config)
  add_subdirectory(server)
endif()
if(TARGET armbench)
  add_subdirectory(client)
  add_subdirectory(fuzz)
  # Not in the sanitizer build: what it would install needs -fsanitize at every link.
  if(NOT ARMBENCH_SANITIZE AND NOT ARMBENCH_FUZZ)
    add_subdirectory(install)
  endif()
endif()
add_subdirectory(layering)
