armbench_test(armbench_sim_test
  SOURCES
    allocation_test.cc
    controllability_test.cc
    divergence_test.cc
    metrics_doc_test.cc
    metrics_test.cc
    signals_test.cc
    simulation_test.cc
    stability_test.cc
  LIBS armbench::sim)
target_compile_definitions(armbench_sim_test PRIVATE ARMBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(ARMBENCH_SANITIZE)
  # allocation_test.cc must not interpose malloc under ASan. GCC says so with
  # __SANITIZE_ADDRESS__, clang 14 does not.
  target_compile_definitions(armbench_sim_test PRIVATE ARMBENCH_SANITIZE=1)
endif()

# The paper's claims, reproduced from the presets (slower: full 20 s runs).
armbench_test(armbench_paper_test
  SOURCES
    paper_test.cc
  LIBS armbench::sim)
