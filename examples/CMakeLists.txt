# The examples, built in the tree (the top CMakeLists.txt adds this folder) or on their own
# against an installed armbench (docs/operations.md, "Installing"):
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=/usr/local
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)  # on its own
  cmake_minimum_required(VERSION 3.25)
  project(armbench_examples LANGUAGES CXX)
  find_package(armbench 0.1 REQUIRED)
endif()

add_executable(armbench_example run_paper_arm.cc)
target_link_libraries(armbench_example PRIVATE armbench::sim armbench::warnings)
