# What armbench's libraries link, each a Debian package (packages.txt); nothing is downloaded at
# build time. Included by the build (cmake/dependencies.cmake) and, installed beside it, by
# find_package(armbench) (armbench-config.cmake): the libraries are static, so a program that
# links one links what it links too, and the package's targets name these.
if(CMAKE_FIND_PACKAGE_NAME STREQUAL "armbench")
  # In find_package(armbench): a missing dependency makes armbench not found, saying which.
  include(CMakeFindDependencyMacro)
  macro(armbench_find_package)
    find_dependency(${ARGV})
  endmacro()
else()
  macro(armbench_find_package)
    find_package(${ARGV} REQUIRED)
  endmacro()
endif()

armbench_find_package(Eigen3 3.4 NO_MODULE)
armbench_find_package(absl)
armbench_find_package(PkgConfig)

# Bullet in double precision: the -float64 libraries and BT_USE_DOUBLE_PRECISION on every
# target that sees a Bullet header (the Debian default library is single precision).
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
# muparser at the version scenes/expression.cc was written for (a configure with another fails).
include(${CMAKE_CURRENT_LIST_DIR}/muparser_pin.cmake)
# URDF arms: urdfdom parses the model; TinyXML (its XML parser) reports a syntax error's line.
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)

# The gRPC service (proto/, server/) and the CLI.
armbench_find_package(Protobuf)
armbench_find_package(gRPC CONFIG)
armbench_find_package(spdlog)
armbench_find_package(CLI11 CONFIG)
# Scenario files and suites of the CLI.
armbench_find_package(yaml-cpp CONFIG)
# The results store (store/): SQLite files, zlib for stored samples, OpenSSL's SHA-256 for the
# request hash of a run's provenance.
armbench_find_package(SQLite3)
pkg_check_modules(PQXX REQUIRED IMPORTED_TARGET libpqxx)
# The web dashboard's HTTP server (dashboard/): libcpp-httplib-dev.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# MATLAB files of a run (--export mat): libmatio-dev.
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
# JSON outputs with sorted keys (nlohmann::json's objects are ordered maps).
armbench_find_package(nlohmann_json 3)
armbench_find_package(ZLIB)
armbench_find_package(OpenSSL)
