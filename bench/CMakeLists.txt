add_executable(armbench_bench
  plant_bench.cc
  closed_loop_bench.cc
)
target_link_libraries(armbench_bench PRIVATE armbench::sim armbench::scenes benchmark::benchmark_main
                                             armbench::warnings)
