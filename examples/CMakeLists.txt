add_executable(armbench_example run_paper_arm.cc)
target_link_libraries(armbench_example PRIVATE armbench::sim armbench::warnings)
add_executable(armbench_dt_sweep dt_sweep.cc)
target_link_libraries(armbench_dt_sweep PRIVATE armbench::sim armbench::warnings)
