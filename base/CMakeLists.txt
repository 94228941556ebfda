# The bottom library: field paths and bound checks shared by every layer (header-only).
add_library(armbench_base INTERFACE)
add_library(armbench::base ALIAS armbench_base)
armbench_include_folder(armbench_base base INTERFACE)
target_link_libraries(armbench_base INTERFACE absl::status absl::statusor absl::strings)
