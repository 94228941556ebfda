# Every dependency is a Debian package (see packages.txt); nothing is downloaded at build time.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(absl REQUIRED)
find_package(PkgConfig REQUIRED)

# Bullet in double precision: the -float64 libraries and BT_USE_DOUBLE_PRECISION on every
# target that sees a Bullet header (the Debian default library is single precision).
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
# muparser at the version scenes/expression.cc was written for (a configure with another fails).
include(${CMAKE_CURRENT_LIST_DIR}/muparser_pin.cmake)
# URDF arms: urdfdom parses the model; TinyXML (its XML parser) reports a syntax error's line.
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)

find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

# The gRPC service (proto/, server/) and the CLI.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
# Scenario files and suites of the CLI.
find_package(yaml-cpp CONFIG REQUIRED)
# The results store (store/): SQLite files, zlib for stored samples, OpenSSL's SHA-256 for the
# request hash of a run's provenance.
find_package(SQLite3 REQUIRED)
pkg_check_modules(PQXX REQUIRED IMPORTED_TARGET libpqxx)
# MATLAB files of a run (--export mat): libmatio-dev.
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
# JSON outputs with sorted keys (nlohmann::json's objects are ordered maps).
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenSSL REQUIRED)
