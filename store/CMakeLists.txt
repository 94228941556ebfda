# armbench_store: the results store (store/store.h; SQLite files, PostgreSQL through libpqxx), the recorder the server hands
# every ended run to, the store's RPCs as functions, and the runs' provenance.

# The git commit, in a file of its own rewritten only when the commit changes.
set(ARMBENCH_GIT_COMMIT_CC ${CMAKE_CURRENT_BINARY_DIR}/git_commit.cc)
add_custom_target(armbench_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${ARMBENCH_GIT_COMMIT_CC}
          -P ${PROJECT_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${ARMBENCH_GIT_COMMIT_CC}
  COMMENT "git describe --always --dirty"
  VERBATIM)

add_library(armbench_store
  build_info.cc
  postgres_store.cc
  provenance.cc
  recorder.cc
  row_codec.cc
  run_queries.cc
  schema.cc
  sqlite_store.cc
  store.cc
  ${ARMBENCH_GIT_COMMIT_CC}
)
armbench_library_name(armbench_store store)
add_dependencies(armbench_store armbench_git_commit)
armbench_include_folder(armbench_store store PUBLIC)
target_link_libraries(armbench_store
  PUBLIC armbench::base armbench::proto absl::status absl::statusor absl::time
  PRIVATE SQLite::SQLite3 PkgConfig::PQXX OpenSSL::Crypto ZLIB::ZLIB PkgConfig::BULLET64 Eigen3::Eigen
          gRPC::grpc++ spdlog::spdlog absl::strings absl::str_format absl::cleanup
          armbench::warnings)
target_compile_definitions(armbench_store PRIVATE ARMBENCH_VERSION="${PROJECT_VERSION}"
                                                  ARMBENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
