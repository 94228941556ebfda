# The installed CMake package: `cmake --install build --prefix P` gives P/bin/armbench,
# P/bin/armbench-server, P/share/armbench/models/, the headers under P/include/armbench/<layer>/
# (and the generated armbench/v1/*.pb.h), the static libraries and P/lib/cmake/armbench/, so
# that a project outside the tree builds with
#   find_package(armbench 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE armbench::sim)
# (examples/CMakeLists.txt; the ctest install.cmake_package builds it so).
include(CMakePackageConfigHelpers)

# Every installed header is under this directory, which the exported targets carry as their
# include directory: `#include "sim/simulation.h"` resolves in the tree and installed alike.
set(ARMBENCH_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/armbench)
set(ARMBENCH_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/armbench)

# Names a library armbench::<name>, in the tree (its alias) and in the installed package (its
# export name), and installs it with the package's targets.
function(armbench_library_name target name)
  add_library(armbench::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS ${target} EXPORT armbench-targets COMPONENT development
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# The headers of a layer's folder (and its subfolders: client/figures/) under
# include/armbench/<layer>/. proto/'s headers are generated: proto/CMakeLists.txt installs them.
function(armbench_install_layer layer)
  if(layer STREQUAL "proto")
    return()
  endif()
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${layer}/
          DESTINATION ${ARMBENCH_INSTALL_INCLUDEDIR}/${layer} COMPONENT development
          FILES_MATCHING PATTERN "*.h"
          PATTERN "python" EXCLUDE)  # client/python: the Python module, installed as one
endfunction()

# armbench-config.cmake, its version file, the targets, and the dependency files they include;
# the same files in the build directory, with the targets as built (export()), so that a project
# may also use a build tree without installing it (-DCMAKE_PREFIX_PATH=/path/to/build).
function(armbench_install_package)
  install(EXPORT armbench-targets NAMESPACE armbench:: DESTINATION ${ARMBENCH_INSTALL_CMAKEDIR}
          COMPONENT development)
  export(EXPORT armbench-targets NAMESPACE armbench::
         FILE ${PROJECT_BINARY_DIR}/armbench-targets.cmake)
  foreach(file library_dependencies.cmake muparser_pin.cmake)
    configure_file(${PROJECT_SOURCE_DIR}/cmake/${file} ${PROJECT_BINARY_DIR}/${file} COPYONLY)
  endforeach()
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/armbench-config.cmake.in
                                ${PROJECT_BINARY_DIR}/armbench-config.cmake
                                INSTALL_DESTINATION ${ARMBENCH_INSTALL_CMAKEDIR})
  # 0.y: a new minor version may change the API.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/armbench-config-version.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/armbench-config.cmake
                ${PROJECT_BINARY_DIR}/armbench-config-version.cmake
                ${PROJECT_SOURCE_DIR}/cmake/library_dependencies.cmake
                ${PROJECT_SOURCE_DIR}/cmake/muparser_pin.cmake
          DESTINATION ${ARMBENCH_INSTALL_CMAKEDIR} COMPONENT development)
endfunction()
