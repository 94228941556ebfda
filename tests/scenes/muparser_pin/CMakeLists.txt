# Configures the muparser pin (cmake/muparser_pin.cmake) against a muparser.pc claiming
# FAKE_VERSION, put first on pkg-config's path: the ctests scenes.muparser_pin_* (tests/scenes/).
cmake_minimum_required(VERSION 3.25)
project(armbench_muparser_pin NONE)
set(pc_dir ${CMAKE_CURRENT_BINARY_DIR}/pkgconfig)
file(WRITE ${pc_dir}/muparser.pc
  "Name: muparser\nDescription: muparser of another version\nVersion: ${FAKE_VERSION}\n"
  "Libs:\nCflags:\n")
set(ENV{PKG_CONFIG_PATH} "${pc_dir}")
find_package(PkgConfig REQUIRED)
include(${ARMBENCH_SOURCE_DIR}/cmake/muparser_pin.cmake)
message(STATUS "muparser ${MUPARSER_VERSION} accepted")
