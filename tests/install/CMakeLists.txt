# make install and make deb, from the built tree (docs/operations.md, "Installing"): the installed
# CMake package builds examples/ as a project of its own, and the Debian package holds what it
# should and runs unpacked. SERIAL: each installs the whole tree (I/O) and compiles.
add_test(NAME install.cmake_package
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cmake_package_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${PROJECT_VERSION} ${CMAKE_INSTALL_LIBDIR})
add_test(NAME install.debian_package
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/debian_package_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${PROJECT_VERSION})
set_tests_properties(install.cmake_package install.debian_package PROPERTIES
  LABELS install RUN_SERIAL TRUE TIMEOUT 300)
