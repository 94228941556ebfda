# One file including every header installed under an armbench prefix, compiled against the
# installed package alone (install.cmake_package): a header that includes one not installed
# (a generated one, a test helper) or needs what its target does not carry fails here.
cmake_minimum_required(VERSION 3.25)
project(armbench_all_headers LANGUAGES CXX)
find_package(armbench REQUIRED)

# Every header the package installed: they all live in its one include directory.
get_target_property(include_dir armbench::base INTERFACE_INCLUDE_DIRECTORIES)
file(GLOB_RECURSE headers RELATIVE ${include_dir} ${include_dir}/*.h)
list(LENGTH headers count)
if(count LESS 100)
  message(FATAL_ERROR "${count} headers under ${include_dir}: fewer than the tree's layers hold")
endif()
set(source "")
foreach(header IN LISTS headers)
  string(APPEND source "#include \"${header}\"\n")
endforeach()
file(WRITE ${PROJECT_BINARY_DIR}/all_headers.cc "${source}")
message(STATUS "armbench: ${count} installed headers")

add_library(armbench_all_headers OBJECT ${PROJECT_BINARY_DIR}/all_headers.cc)
# The targets whose headers these are, among them every library of the package.
target_link_libraries(armbench_all_headers PRIVATE armbench::client armbench::server
                                                   armbench::in_process)
