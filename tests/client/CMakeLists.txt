# The CLI: unit tests of its pieces, tests that run the real `armbench` binary, and the paper's
# suite (bench/paper.yaml) as a ctest entry, so `make test` fails when armbench stops
# reproducing the paper.
find_package(PNG REQUIRED)  # the figure tests read the PNGs (libpng-dev)
armbench_test(armbench_client_test
  SOURCES cli_test.cc connection_test.cc exit_code_test.cc manifest_test.cc options_test.cc stability_test.cc
          stream_check_test.cc study_command_test.cc study_output_test.cc study_random_test.cc
          study_runner_test.cc study_spec_test.cc suite_test.cc summary_test.cc
  LIBS armbench::client armbench::server PNG::PNG)
add_dependencies(armbench_client_test armbench armbench-server)
# The CLI tests' files share helper names in anonymous namespaces.
set_target_properties(armbench_client_test PROPERTIES UNITY_BUILD OFF)
target_compile_definitions(armbench_client_test PRIVATE
  ARMBENCH_BIN="$<TARGET_FILE:armbench>"
  ARMBENCH_SERVER_BINARY="$<TARGET_FILE:armbench-server>"
  ARMBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The figures library alone: the M4 reduction, the scripts, the pictures gnuplot draws from them
# (run, compare, study and stability figures).
armbench_test(armbench_figures_test
  SOURCES figures/figure_title_test.cc figures/plots_test.cc
          figures/stability_figures_test.cc figures/study_figures_test.cc
  LIBS armbench::figures armbench::controllers PNG::PNG)
set_target_properties(armbench_figures_test PROPERTIES UNITY_BUILD OFF)

# The README's quick start as written (tests/client/readme_quickstart_test.py), its last command
# the CI recipe over bench/paper.yaml: the ctest that checks the paper's claims over their whole
# horizons. Its runs stay in its store, which .ci/run shows (armbench history).
add_test(NAME client.readme_quick_start
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/readme_quickstart_test.py
          ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/quick-start)
set_tests_properties(client.readme_quick_start PROPERTIES TIMEOUT 1200 LABELS paper
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/client/python")  # the README's
# The URDF arms' suite (bench/urdf.yaml): panda7-faults and ur5-faults.
add_test(NAME client.urdf_suite
  COMMAND armbench bench ${PROJECT_SOURCE_DIR}/bench/urdf.yaml
          --junit ${CMAKE_CURRENT_BINARY_DIR}/urdf-junit.xml --no-progress)
set_tests_properties(client.urdf_suite PROPERTIES TIMEOUT 900 LABELS paper
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME}")
# The fault matrix's suite (bench/faults.yaml): which laws survive which fault class.
add_test(NAME client.fault_suite
  COMMAND armbench bench ${PROJECT_SOURCE_DIR}/bench/faults.yaml
          --junit ${CMAKE_CURRENT_BINARY_DIR}/faults-junit.xml --no-progress)
set_tests_properties(client.fault_suite PROPERTIES TIMEOUT 900 LABELS paper
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME}")

# The Python tests import the package the build assembles (client/python/CMakeLists.txt: the
# sources with the generated stubs), with Debian's python3 (python3-grpcio, python3-numpy, …).
set(ARMBENCH_PYTHONPATH "PYTHONPATH=${PROJECT_BINARY_DIR}/client/python")

# The Python module (client/python/armbench) and examples/python_pd.py against a real server.
add_test(NAME client.python_client
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py
          $<TARGET_FILE:armbench-server> ${PROJECT_SOURCE_DIR}/examples/python_pd.py)
set_tests_properties(client.python_client PROPERTIES
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME};${ARMBENCH_PYTHONPATH}"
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
  ENVIRONMENT "${ARMBENCH_PYTHONPATH}"
  TIMEOUT 180)

# Studies from Python (armbench.study) over two real replicas.
add_test(NAME client.python_study
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_study_test.py
          $<TARGET_FILE:armbench-server> $<TARGET_FILE:armbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(client.python_study PROPERTIES
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME};${ARMBENCH_PYTHONPATH}" TIMEOUT 300)

# The Python module over mutual TLS (certificates made by the openssl CLI at test time).
add_test(NAME client.python_tls
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_tls_test.py
          $<TARGET_FILE:armbench-server> $<TARGET_FILE:armbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(client.python_tls PROPERTIES
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME};${ARMBENCH_PYTHONPATH}"
  TIMEOUT 180)

# Both clients against a hostile server (tests/client/fake_server.py, in the test's process on a
# free loopback port): the CLI's exit status, message and files, the Python module's errors and
# what they keep, for every way a stream can break its contract or end early.
add_test(NAME client.hostile_server
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/hostile_server_test.py
          $<TARGET_FILE:armbench>)
set_tests_properties(client.hostile_server PROPERTIES
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME};${ARMBENCH_PYTHONPATH}"
  TIMEOUT 300)

# The Python package installed as a user installs it: pip into a venv of Debian's python3 with
# --system-site-packages, imported from elsewhere with no PYTHONPATH, a run against a real
# server; the import's message naming the Debian packages when grpc is missing; the install
# rule's lib/python3/dist-packages/armbench/.
add_test(NAME client.python_package
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_package_test.py
          ${PROJECT_BINARY_DIR}/client/python $<TARGET_FILE:armbench-server> ${CMAKE_COMMAND}
          ${PROJECT_BINARY_DIR} ${PROJECT_VERSION})
set_tests_properties(client.python_package PROPERTIES
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME}" TIMEOUT 300)

# Python on par with the CLI: save/load, DataFrames, plots in the CLI's palette, the
# variant syntax, ArmbenchError for unknown names, a Python law's recorded states.
add_test(NAME client.python_on_par
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_on_par_test.py
          $<TARGET_FILE:armbench-server> $<TARGET_FILE:armbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(client.python_on_par PROPERTIES
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME};${ARMBENCH_PYTHONPATH};MPLBACKEND=Agg"
  TIMEOUT 300)

# `--export mat`: trajectory.mat read back with scipy.io.loadmat and compared with the CSV.
add_test(NAME client.mat_export
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mat_export_test.py $<TARGET_FILE:armbench>)
set_tests_properties(client.mat_export PROPERTIES
  ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME}" TIMEOUT 180)
