add_executable(armbench_example run_paper_arm.cc)
target_link_libraries(armbench_example PRIVATE armbench::sim armbench::warnings)
