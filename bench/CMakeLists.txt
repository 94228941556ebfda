add_executable(armbench_bench
  build_bench.cc
  plant_bench.cc
  closed_loop_bench.cc
  control_bench.cc
  stream_bench.cc
  sweep_bench.cc
)
target_link_libraries(armbench_bench PRIVATE armbench::sim armbench::scenes benchmark::benchmark_main
                                             PkgConfig::BULLET64 armbench::warnings)
# plant_bench.cc steps the arm through a btMultiBodyDynamicsWorld: double-precision Bullet headers.
target_compile_definitions(armbench_bench PRIVATE BT_USE_DOUBLE_PRECISION)
# stream_bench.cc: every sample over loopback TCP through armbench-server's library.
target_link_libraries(armbench_bench PRIVATE armbench::server spdlog::spdlog)

# armbench_load: issue 10's findings 1-5 reproduced against an armbench-server binary (loopback
# only, bounded); `build/bench/armbench_load --server-binary build/server/armbench-server`.
add_executable(armbench_load load_tool.cc)
target_link_libraries(armbench_load PRIVATE armbench::proto gRPC::grpc++ CLI11::CLI11
                                            armbench::warnings)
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
