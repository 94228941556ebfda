# libFuzzer targets. `make fuzz` builds them with clang-14 and ARMBENCH_FUZZ=ON
# (-fsanitize=fuzzer,address,undefined) into build-sanitize/ (the sanitizer pass's build) and runs each for a bounded time on its
# corpus (corpus/<target>/). In every other build the same sources link replay_main.cc instead,
# and the ctest fuzz.<target>_corpus replays the committed corpus once.
function(armbench_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  set(target armbench_${name}_fuzzer)
  add_executable(${target} ${F_SOURCES})
  target_link_libraries(${target} PRIVATE ${F_LIBS} armbench::warnings)
  if(ARMBENCH_FUZZ)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${target} PRIVATE replay_main.cc)
    add_test(NAME fuzz.${name}_corpus
             COMMAND ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz.${name}_corpus PROPERTIES TIMEOUT 300 LABELS fuzz)
  endif()
endfunction()

armbench_fuzzer(request SOURCES request_fuzzer.cc LIBS armbench::server)
armbench_fuzzer(scenario_file SOURCES scenario_file_fuzzer.cc LIBS armbench::config)
armbench_fuzzer(expression SOURCES expression_fuzzer.cc LIBS armbench::scenes)
armbench_fuzzer(urdf SOURCES urdf_fuzzer.cc LIBS armbench::scenes PkgConfig::TINYXML)
