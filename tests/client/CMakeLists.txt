# The CLI: unit tests of its pieces, tests that run the real `armbench` binary, and the paper's
# suite (bench/paper.yaml) as a ctest entry, so `make test` fails when armbench stops
# reproducing the paper.
armbench_test(armbench_client_test
  SOURCES cli_test.cc connection_test.cc overrides_test.cc scenario_file_test.cc suite_test.cc
          summary_test.cc
  LIBS armbench::client armbench::server)
add_dependencies(armbench_client_test armbench)
target_compile_definitions(armbench_client_test PRIVATE
  ARMBENCH_BIN="$<TARGET_FILE:armbench>"
  ARMBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_test(NAME client.paper_suite
  COMMAND armbench bench ${PROJECT_SOURCE_DIR}/bench/paper.yaml
          --junit ${CMAKE_CURRENT_BINARY_DIR}/paper-junit.xml --no-progress)
set_tests_properties(client.paper_suite PROPERTIES TIMEOUT 900 LABELS paper)

# The Python client against a real server (Debian's python3-grpcio, not a virtualenv's Python).
add_test(NAME client.python_client
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py
          $<TARGET_FILE:armbench-server> ${PROJECT_SOURCE_DIR}/client/python/armbench_client.py)
set_tests_properties(client.python_client PROPERTIES
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/proto/python" TIMEOUT 180)

# The Python client over mutual TLS (certificates made by the openssl CLI at test time).
add_test(NAME client.python_tls
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_tls_test.py
          $<TARGET_FILE:armbench-server> ${PROJECT_SOURCE_DIR}/client/python/armbench_client.py)
set_tests_properties(client.python_tls PROPERTIES
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/proto/python" TIMEOUT 180)
