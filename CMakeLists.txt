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

# `make test-sanitize`: every target with AddressSanitizer and UndefinedBehaviorSanitizer, any
# UB report fatal, asserts on (configure with CMAKE_BUILD_TYPE=Debug: -O1, no NDEBUG).
# The Debian libraries (gRPC, abseil, protobuf, Bullet) are not instrumented: ASan still sees
# every access our code makes, and their allocations go through its malloc.
# float-cast-overflow (a double out of an integer's range, cast) is part of clang's "undefined"
# but not of GCC's: named explicitly.
option(ARMBENCH_SANITIZE "build with -fsanitize=address,undefined" OFF)
if(ARMBENCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()

# `make fuzz`: the libFuzzer targets of tests/fuzz/ with clang (Debian's clang-14), everything
# they link instrumented for coverage, ASan and UBSan.
option(ARMBENCH_FUZZ "build the libFuzzer targets (needs clang)" OFF)
if(ARMBENCH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ARMBENCH_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings as an interface target, linked PRIVATE by every armbench target.
add_library(armbench_warnings INTERFACE)
add_library(armbench::warnings ALIAS armbench_warnings)
target_compile_options(armbench_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                   -Wno-sign-conversion)

add_subdirectory(base)
add_subdirectory(controllers)
add_subdirectory(scenes)
add_subdirectory(scenarios)
add_subdirectory(sim)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/proto/CMakeLists.txt)
  add_subdirectory(proto)
  add_subdirectory(config)
  add_subdirectory(server)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/client/CMakeLists.txt)
  add_subdirectory(client)
endif()

if(PROJECT_IS_TOP_LEVEL)
  enable_testing()
  add_subdirectory(tests)
  # Benchmarks measure nothing useful under ASan, and no test runs them: the sanitizer and fuzz
  # builds (CI time) leave them out.
  if(NOT ARMBENCH_SANITIZE AND NOT ARMBENCH_FUZZ)
    add_subdirectory(bench)
  endif()
  add_subdirectory(examples)
endif()
