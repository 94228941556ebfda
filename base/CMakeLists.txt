# The bottom library: field paths and bound checks shared by every layer (header-only).
add_library(armbench_base INTERFACE)
add_library(armbench::base ALIAS armbench_base)
target_include_directories(armbench_base INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(armbench_base INTERFACE absl::status absl::statusor absl::strings)
