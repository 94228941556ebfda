# The bottom library: field paths and bound checks shared by every layer (header-only).
add_library(armbench_base INTERFACE)
armbench_library_name(armbench_base base)
armbench_include_folder(armbench_base base INTERFACE)
target_link_libraries(armbench_base INTERFACE absl::status absl::statusor absl::strings)
# The headers are C++20: every layer links base, so a program using any of them is compiled so.
target_compile_features(armbench_base INTERFACE cxx_std_20)
