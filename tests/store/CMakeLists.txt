armbench_test(armbench_store_test
  SOURCES
    postgres_store_test.cc
    provenance_test.cc
    recorder_test.cc
    run_queries_test.cc
    sqlite_store_test.cc
  LIBS armbench::store SQLite::SQLite3)
target_compile_definitions(armbench_store_test PRIVATE
                           ARMBENCH_VERSION_FOR_TEST="${PROJECT_VERSION}")
