# armbench_dashboard: the web dashboard over a results store: its JSON API (api.cc), the
# cpp-httplib server (http_server.cc) and the site's pages (site/, embedded at build time).
set(ARMBENCH_SITE_FILES
  "/|text/html|${CMAKE_CURRENT_SOURCE_DIR}/site/index.html"
  "/app.js|application/x-javascript|${CMAKE_CURRENT_SOURCE_DIR}/site/app.js"
  "/style.css|text/css|${CMAKE_CURRENT_SOURCE_DIR}/site/style.css"
)
set(site_sources)
foreach(entry IN LISTS ARMBENCH_SITE_FILES)
  string(REGEX REPLACE "^.*\\|" "" file "${entry}")
  list(APPEND site_sources ${file})
endforeach()
set(ARMBENCH_SITE_CC ${CMAKE_CURRENT_BINARY_DIR}/site_files.cc)
add_custom_command(
  OUTPUT ${ARMBENCH_SITE_CC}
  COMMAND ${CMAKE_COMMAND} "-DFILES=${ARMBENCH_SITE_FILES}" -DOUT=${ARMBENCH_SITE_CC}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_site.cmake
  DEPENDS ${site_sources} ${CMAKE_CURRENT_SOURCE_DIR}/embed_site.cmake
  COMMENT "embedding dashboard/site/"
  VERBATIM)

add_library(armbench_dashboard
  api.cc
  http_server.cc
  ${ARMBENCH_SITE_CC}
)
armbench_library_name(armbench_dashboard dashboard)
armbench_include_folder(armbench_dashboard dashboard PUBLIC)
target_link_libraries(armbench_dashboard
  PUBLIC armbench::store absl::status absl::statusor
  PRIVATE armbench::config armbench::sim armbench::proto PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
          protobuf::libprotobuf absl::strings armbench::warnings)
