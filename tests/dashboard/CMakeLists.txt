armbench_test(armbench_dashboard_test
  SOURCES
    api_test.cc
    http_server_test.cc
  LIBS armbench::dashboard armbench::store PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)

# The pages in headless Chromium (python3-selenium, chromium, chromium-driver: packages.txt
# [test]) against armbench-server --http over a store the test fills with the CLI; skipped when
# Chromium is absent. Screenshots go to the build tree's tests/dashboard/screenshots/.
if(TARGET armbench AND TARGET armbench-server)
  add_test(NAME dashboard.browser
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py
                   --armbench $<TARGET_FILE:armbench>
                   --server $<TARGET_FILE:armbench-server>
                   --out ${CMAKE_CURRENT_BINARY_DIR}/browser)
  # 77: skipped (no Chromium). It loads the machine (a browser, simulations): alone.
  set_tests_properties(dashboard.browser PROPERTIES SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
                       TIMEOUT 600 ENVIRONMENT "${ARMBENCH_TEST_DATA_HOME}")
endif()
