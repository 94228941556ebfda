add_library(armbench_scenes
  arm_dynamics.cc
  bullet_arm.cc
  expression.cc
  fault_model.cc
  mimo_plant.cc
  plant_factory.cc
  presets.cc
  reference.cc
)
add_library(armbench::scenes ALIAS armbench_scenes)
target_include_directories(armbench_scenes PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(armbench_scenes
  PUBLIC armbench::base armbench::controllers Eigen3::Eigen absl::status absl::statusor absl::strings
  PRIVATE PkgConfig::BULLET64 PkgConfig::MUPARSER armbench::warnings)
# Bullet headers are double precision only with this define (bullet-float64.pc sets it too).
target_compile_definitions(armbench_scenes PRIVATE BT_USE_DOUBLE_PRECISION)
set_target_properties(armbench_scenes PROPERTIES UNITY_BUILD ON)
