armbench_test(armbench_scenarios_test
  SOURCES
    presets_test.cc
  LIBS armbench::scenarios)
