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

include(GNUInstallDirs)
include(cmake/dependencies.cmake)

# What `cmake --install` puts where (docs/operations.md, "Installing"): install rules that name
# no component are the runtime's (the binaries, the models, the Python module), which the Debian
# package ships; the headers, static libraries and the CMake package are `development`
# (cmake/install.cmake), installed by `make install` but not packaged.
set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME runtime)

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

include(cmake/install.cmake)

# Warnings as an interface target, linked PRIVATE by every armbench target (exported too: the
# static libraries name it among what they link).
add_library(armbench_warnings INTERFACE)
armbench_library_name(armbench_warnings warnings)
target_compile_options(armbench_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                   -Wno-sign-conversion)

# The layers, lowest first (docs/design.md: what each holds). A file includes only headers of its
# own layer and of the layers below it, and the build enforces it: a library's include directory
# is build/include/<layer>/, holding one link, <layer> -> its folder, so a library sees only its
# own folder and those of the libraries it links (armbench_include_folder); a library that links
# a higher layer fails the configure (armbench_check_layer_links). The ctest
# layering.no_upward_include (tests/layering/check_layers.py) reads this list too and lists every
# #include that reaches above its file's layer, in the libraries, their tests and bench/.
set(ARMBENCH_LAYERS base controllers scenes scenarios sim proto config store dashboard server
                    client)

# Gives `target` the include directory build/include/<folder>/ holding only <folder> -> the
# source folder: `#include "<folder>/…"` resolves, no other folder of the tree does. Installed,
# every layer's headers are in one directory, include/armbench/<layer>/ (armbench_install_layer).
function(armbench_include_folder target folder scope)
  set(dir ${PROJECT_BINARY_DIR}/include/${folder})
  file(MAKE_DIRECTORY ${dir})
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${folder} ${dir}/${folder} SYMBOLIC)
  target_include_directories(${target} ${scope} $<BUILD_INTERFACE:${dir}>
                                                $<INSTALL_INTERFACE:${ARMBENCH_INSTALL_INCLUDEDIR}>)
endfunction()

foreach(layer IN LISTS ARMBENCH_LAYERS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
    armbench_install_layer(${layer})
  endif()
endforeach()
armbench_install_package()

if(PROJECT_IS_TOP_LEVEL)
  enable_testing()
  add_subdirectory(tests)
  # Benchmarks measure nothing useful under ASan, and no test runs them: the sanitizer and fuzz
  # builds (CI time) leave them out.
  if(NOT ARMBENCH_SANITIZE AND NOT ARMBENCH_FUZZ)
    add_subdirectory(bench)
  endif()
  add_subdirectory(examples)
  include(cmake/packaging.cmake)
endif()

# Every target of a layer's folder links only targets of its own layer and of the layers below
# it (otherwise their include directories would reach its files).
function(armbench_check_layer_links)
  foreach(layer IN LISTS ARMBENCH_LAYERS)
    list(FIND ARMBENCH_LAYERS ${layer} rank)
    if(NOT EXISTS ${PROJECT_SOURCE_DIR}/${layer}/CMakeLists.txt)
      continue()
    endif()
    set(dirs ${PROJECT_SOURCE_DIR}/${layer})
    while(dirs)
      list(POP_FRONT dirs dir)
      get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
      list(APPEND dirs ${subdirs})
      get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
      foreach(target IN LISTS targets)
        get_target_property(direct ${target} LINK_LIBRARIES)
        get_target_property(interface ${target} INTERFACE_LINK_LIBRARIES)
        foreach(dep IN LISTS direct interface)
          string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" dep "${dep}")
          if(NOT TARGET ${dep})
            continue()
          endif()
          get_target_property(aliased ${dep} ALIASED_TARGET)
          if(aliased)
            set(dep ${aliased})
          endif()
          get_target_property(dep_dir ${dep} SOURCE_DIR)
          file(RELATIVE_PATH dep_path ${PROJECT_SOURCE_DIR} ${dep_dir})
          string(REGEX REPLACE "/.*" "" dep_layer "${dep_path}")
          list(FIND ARMBENCH_LAYERS "${dep_layer}" dep_rank)
          if(dep_rank GREATER rank)
            string(REPLACE ";" " " order "${ARMBENCH_LAYERS}")
            message(FATAL_ERROR "${target} (layer ${layer}) links ${dep} of ${dep_layer}, a layer "
                                "above it (ARMBENCH_LAYERS, lowest first: ${order})")
          endif()
        endforeach()
      endforeach()
    endwhile()
  endforeach()
endfunction()
armbench_check_layer_links()
