cmake_minimum_required(VERSION 3.25)
project(armbench VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(cmake/dependencies.cmake)

# Warnings as an interface target, linked PRIVATE by every armbench target.
add_library(armbench_warnings INTERFACE)
add_library(armbench::warnings ALIAS armbench_warnings)
target_compile_options(armbench_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                   -Wno-sign-conversion)

add_subdirectory(base)
add_subdirectory(controllers)
add_subdirectory(scenes)
add_subdirectory(sim)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/proto/CMakeLists.txt)
  add_subdirectory(proto)
  add_subdirectory(server)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/client/CMakeLists.txt)
  add_subdirectory(client)
endif()

if(PROJECT_IS_TOP_LEVEL)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(bench)
  add_subdirectory(examples)
endif()
