armbench_test(armbench_sim_test
  SOURCES
    allocation_test.cc
    controllability_test.cc
    divergence_test.cc
    fault_stages_test.cc
    m4_test.cc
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
if(ARMBENCH_SANITIZE)
  # The paper's claims over their whole horizons (millions of steps each, about 260 s of CPU
  # under ASan): labelled paper, which the sanitizer pass leaves to make test (Makefile).
  foreach(shard 0 1 2)
    set_tests_properties(armbench_paper_test.shard${shard} PROPERTIES LABELS paper)
  endforeach()
endif()
