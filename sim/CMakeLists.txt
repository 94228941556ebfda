add_library(armbench_sim
  controllability.cc
  divergence.cc
  metrics.cc
  m4.cc
  metrics_doc.cc
  palette.cc
  signals.cc
  simulation.cc
  stability.cc
)
armbench_library_name(armbench_sim sim)
armbench_include_folder(armbench_sim sim PUBLIC)
target_link_libraries(armbench_sim
  PUBLIC armbench::scenarios armbench::scenes armbench::controllers
  # controllability.cc: the pre-run check's memo (a hash map under a mutex).
  PRIVATE absl::flat_hash_map absl::synchronization armbench::warnings)
set_target_properties(armbench_sim PROPERTIES UNITY_BUILD ON)
