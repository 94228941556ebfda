# The CLI: unit tests of its pieces, tests that run the real `armbench` binary, and the paper's
# suite (bench/paper.yaml) as a ctest entry, so `make test` fails when armbench stops
# reproducing the paper.
armbench_test(armbench_client_test
  SOURCES cli_test.cc connection_test.cc exit_code_test.cc manifest_test.cc options_test.cc stability_test.cc
          stream_check_test.cc study_command_test.cc study_output_test.cc study_random_test.cc
          study_runner_test.cc study_spec_test.cc suite_test.cc summary_test.cc
  LIBS armbench::client armbench::server)
add_dependencies(armbench_client_test armbench armbench-server)
# The CLI tests' files share helper names in anonymous namespaces.
set_target_properties(armbench_client_test PROPERTIES UNITY_BUILD OFF)
target_compile_definitions(armbench_client_test PRIVATE
  ARMBENCH_BIN="$<TARGET_FILE:armbench>"
  ARMBENCH_SERVER_BINARY="$<TARGET_FILE:armbench-server>"
  ARMBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

find_package(PNG REQUIRED)  # the pixel tests read the PNGs (libpng-dev)
# The figures library alone: the M4 reduction, the scripts, the pictures gnuplot draws from them.
armbench_test(armbench_figures_test
  SOURCES figures/figure_title_test.cc figures/plots_test.cc
  LIBS armbench::figures armbench::controllers PNG::PNG)
set_target_properties(armbench_figures_test PROPERTIES UNITY_BUILD OFF)

# Its runs go to a store of the build's own, which .ci/run shows (armbench history).
add_test(NAME client.paper_suite
  COMMAND armbench --store ${CMAKE_CURRENT_BINARY_DIR}/paper-store.db bench ${PROJECT_SOURCE_DIR}/bench/paper.yaml
          --junit ${CMAKE_CURRENT_BINARY_DIR}/paper-junit.xml --no-progress)
set_tests_properties(client.paper_suite PROPERTIES TIMEOUT 900 LABELS paper
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME}")
# The URDF arms' suite (bench/urdf.yaml): panda7-faults and ur5-faults.
add_test(NAME client.urdf_suite
  COMMAND armbench bench ${PROJECT_SOURCE_DIR}/bench/urdf.yaml
          --junit ${CMAKE_CURRENT_BINARY_DIR}/urdf-junit.xml --no-progress)
set_tests_properties(client.urdf_suite PROPERTIES TIMEOUT 900 LABELS paper
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME}")

# The Python module (client/python/armbench) and examples/python_pd.py against a real server
# (Debian's python3-grpcio and python3-numpy, not a virtualenv's Python).
add_test(NAME client.python_client
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py
          $<TARGET_FILE:armbench-server> ${PROJECT_SOURCE_DIR}/examples/python_pd.py)
set_tests_properties(client.python_client PROPERTIES
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME};PYTHONPATH=${PROJECT_SOURCE_DIR}/client/python:${PROJECT_BINARY_DIR}/proto/python"
  TIMEOUT 180)

# The CI recipe (docs/suites.md): a branch compared with the last stored run of main, passing unchanged
# and failing on a lowered gain (a real server with a temporary store).
add_test(NAME client.ci_recipe
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ci_recipe_test.sh $<TARGET_FILE:armbench>
          $<TARGET_FILE:armbench-server> ${CMAKE_CURRENT_SOURCE_DIR}/ci_recipe.yaml)
set_tests_properties(client.ci_recipe PROPERTIES TIMEOUT 300)

# The Python module's results-store calls against a real server with a temporary store.
add_test(NAME client.python_store
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_store_test.py
          $<TARGET_FILE:armbench-server>)
set_tests_properties(client.python_store PROPERTIES
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/client/python:${PROJECT_BINARY_DIR}/proto/python"
  TIMEOUT 180)

# Studies from Python (client/python/armbench_study.py) over two real replicas.
add_test(NAME client.python_study
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_study_test.py
          $<TARGET_FILE:armbench-server> $<TARGET_FILE:armbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(client.python_study PROPERTIES
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME};PYTHONPATH=${PROJECT_BINARY_DIR}/proto/python" TIMEOUT 300)

# The Python module over mutual TLS (certificates made by the openssl CLI at test time).
add_test(NAME client.python_tls
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_tls_test.py
          $<TARGET_FILE:armbench-server> $<TARGET_FILE:armbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(client.python_tls PROPERTIES
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME};PYTHONPATH=${PROJECT_SOURCE_DIR}/client/python:${PROJECT_BINARY_DIR}/proto/python"
  TIMEOUT 180)

# Both clients against a hostile server (tests/client/fake_server.py, in the test's process on a
# free loopback port): the CLI's exit status, message and files, the Python module's errors and
# what they keep, for every way a stream can break its contract or end early (issue 28).
add_test(NAME client.hostile_server
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/hostile_server_test.py
          $<TARGET_FILE:armbench>)
set_tests_properties(client.hostile_server PROPERTIES
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME};PYTHONPATH=${PROJECT_SOURCE_DIR}/client/python:${PROJECT_BINARY_DIR}/proto/python"
  TIMEOUT 300)
