armbench_test(armbench_controllers_test
  SOURCES
    core_function_test.cc
    nussbaum_test.cc
    open_loop_test.cc
    pd_test.cc
    proposed_known_test.cc
    proposed_test.cc
    registry_test.cc
    sliding_mode_test.cc
  LIBS armbench::controllers)
