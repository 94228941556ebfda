add_executable(armbench_bench
  build_bench.cc
  plant_bench.cc
  closed_loop_bench.cc
  fault_bench.cc
  fault_stage_bench.cc
  control_bench.cc
  resolve_bench.cc
  store_bench.cc
  stream_bench.cc
  sweep_bench.cc
  urdf_intake_bench.cc
)
target_link_libraries(armbench_bench PRIVATE armbench::sim armbench::scenes benchmark::benchmark_main
                                             PkgConfig::BULLET64 armbench::warnings)
armbench_include_folder(armbench_bench bench PRIVATE)  # bench/loopback.h
# plant_bench.cc steps the arm through a btMultiBodyDynamicsWorld: double-precision Bullet headers.
target_compile_definitions(armbench_bench PRIVATE BT_USE_DOUBLE_PRECISION)
# stream_bench.cc: every sample over loopback TCP through armbench-server's library.
target_link_libraries(armbench_bench PRIVATE armbench::server armbench::store spdlog::spdlog)
target_link_libraries(armbench_bench PRIVATE armbench::config)  # resolve_bench.cc
# control_bench.cc: the lockstep against armbench-server in a process of its own.
target_compile_definitions(armbench_bench PRIVATE
                           ARMBENCH_SERVER_BINARY="$<TARGET_FILE:armbench-server>")
add_dependencies(armbench_bench armbench-server)

# armbench_load: a hostile client's load against an armbench-server binary (loopback only,
# bounded); `build/bench/armbench_load --server-binary build/server/armbench-server`.
add_executable(armbench_load load_tool.cc)
target_link_libraries(armbench_load PRIVATE armbench::proto gRPC::grpc++ CLI11::CLI11
                                            armbench::warnings)
# The stream flood as a check (~25 s, loopback): one round of 10,000 calls opened and reset on
# one connection must not leave the server's RSS high once it settled (untrimmed, glibc keeps
# ~15 KB per call resident: ~150 MB here). Settled: the RSS is read until it is within the bound,
# for up to 60 s after the calls (a niced server on a busy machine drains them seconds late). Not
# under the sanitizers (bench/ is not built there): their allocator is not glibc's.
add_test(NAME armbench_server_flood_rss
         COMMAND armbench_load --server-binary $<TARGET_FILE:armbench-server> --scenario flood
                 --flood-calls 10000 --flood-rounds 1 --flood-settle 2 --flood-settle-max 60
                 --check-flood-rss 120)
set_tests_properties(armbench_server_flood_rss PROPERTIES TIMEOUT 300 LABELS "server;load"
                     RUN_SERIAL TRUE)
# The stream flood's fairness as a check (~40 s, loopback): while one connection opens and
# resets 10,000 Simulate calls, three rounds, an ordinary short Simulate from a second connection
# every 0.2 s must never fail (the callback API has no handler-thread limit to exhaust, and one
# connection holds at most its --max-queue-per-connection share of the pool).
add_test(NAME armbench_server_flood_ordinary
         COMMAND armbench_load --server-binary $<TARGET_FILE:armbench-server> --scenario flood
                 --flood-calls 10000 --flood-rounds 3 --flood-settle 2 --check-flood-ordinary)
set_tests_properties(armbench_server_flood_ordinary PROPERTIES TIMEOUT 300 LABELS "server;load"
                     RUN_SERIAL TRUE)
# A slow reader as a check (~25 s, loopback): a C++ sync client reading one ~220 KB message per
# second is not taken for stalled under the shortest --stall-timeout the server accepts (10 s:
# such a client shows its progress only at gRPC's 5 s backup poll; 3 s would cancel it).
add_test(NAME armbench_server_sync_slow_reader
         COMMAND armbench_load --server-binary $<TARGET_FILE:armbench-server> --scenario slow-reader
                 --reader-chunk-samples 1000 --reader-interval 1 --reader-stall-timeout 10
                 --reader-seconds 15 --check-slow-reader)
set_tests_properties(armbench_server_sync_slow_reader PROPERTIES TIMEOUT 90 LABELS "server;load"
                     RUN_SERIAL TRUE)
# What docs/operations.md tells a client reading small messages slowly (~25 s, loopback): ~3.5 KB messages,
# 20 per second, by a client whose window does not grow by BDP probing, stream on under 10 s.
# (With gRPC's 4 MiB window its transport holds an excess it must read first, during which the
# server sees no sign of its reads: such a reader is cancelled under 10 s, not fixed.)
add_test(NAME armbench_server_small_window_slow_reader
         COMMAND armbench_load --server-binary $<TARGET_FILE:armbench-server> --scenario slow-reader
                 --reader-chunk-samples 10 --reader-interval 0.05 --reader-stall-timeout 10
                 --reader-polling --reader-no-bdp-probe --reader-seconds 15 --check-slow-reader)
set_tests_properties(armbench_server_small_window_slow_reader PROPERTIES TIMEOUT 90
                     LABELS "server;load"
                     RUN_SERIAL TRUE)
# MuJoCo's mj_step on the same URDF arms, when Debian's libmujoco-dev is installed (optional).
# Found by header and library: Debian's mujocoConfig.cmake names a qhull include path that the
# package does not install.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(MUJOCO_LIBRARY mujoco)
if(MUJOCO_INCLUDE_DIR AND MUJOCO_LIBRARY)
  target_sources(armbench_bench PRIVATE mujoco_bench.cc)
  target_include_directories(armbench_bench PRIVATE ${MUJOCO_INCLUDE_DIR})
  target_link_libraries(armbench_bench PRIVATE ${MUJOCO_LIBRARY})
  message(STATUS "bench: MuJoCo found (${MUJOCO_LIBRARY}): BM_MuJoCoStep enabled")
endif()
# sweep_bench.cc: studies through the Sweep RPC and the client's round_robin runner.
target_link_libraries(armbench_bench PRIVATE armbench::client)

# bench/dashboard_timing.py's stores: N copies of a store's runs (the leaderboard over 10,000).
add_executable(armbench_dashboard_fill dashboard_fill.cc)
target_link_libraries(armbench_dashboard_fill PRIVATE armbench::store absl::str_format
                                                      armbench::warnings)
