armbench_test(armbench_base_test
  SOURCES
    check_test.cc
    field_path_test.cc
  LIBS armbench::base)
