# Every dependency is a Debian package (see packages.txt); nothing is downloaded at build time.
# The libraries' own: cmake/library_dependencies.cmake, which the installed package reads too.
include(${CMAKE_CURRENT_LIST_DIR}/library_dependencies.cmake)

# The tests and benchmarks (not installed).
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
