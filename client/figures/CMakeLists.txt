# The CLI's figures, drawn by gnuplot: a run's or a comparison's (plots, their caption from the
# runs' differences to their preset), a study's and the step-size study's.
add_library(armbench_figures STATIC
  figure_title.cc
  history_figures.cc
  plots.cc
  run_figures.cc
  stability_figures.cc
  study_figures.cc
)
armbench_library_name(armbench_figures figures)
target_link_libraries(armbench_figures
  PUBLIC armbench::client_core armbench::proto absl::status absl::statusor
  PRIVATE absl::strings absl::str_format armbench::warnings)

# The palette as JSON for the Python package's plots (client/python/CMakeLists.txt runs it).
add_executable(armbench_palette_json palette_json.cc)
target_link_libraries(armbench_palette_json PRIVATE armbench::figures nlohmann_json::nlohmann_json
                                                    armbench::warnings)
