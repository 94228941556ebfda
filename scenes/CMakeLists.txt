# The bundled URDF models (models/), compiled in as string constants: the server reads no files.
set(ARMBENCH_MODEL_FILES ${PROJECT_SOURCE_DIR}/models/panda.urdf ${PROJECT_SOURCE_DIR}/models/ur5.urdf)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ARMBENCH_MODEL_FILES})
file(READ ${PROJECT_SOURCE_DIR}/models/panda.urdf ARMBENCH_PANDA_URDF)
file(READ ${PROJECT_SOURCE_DIR}/models/ur5.urdf ARMBENCH_UR5_URDF)
configure_file(bundled_models.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/scenes/bundled_models.h @ONLY)
# Installed too, for URDF tools and users' own scenarios (share/armbench/models/).
install(FILES ${ARMBENCH_MODEL_FILES} DESTINATION ${CMAKE_INSTALL_DATADIR}/armbench/models)

add_library(armbench_scenes
  arm_dynamics.cc
  bullet_arm.cc
  expression.cc
  fault_chains.cc
  fault_kinds.cc
  fault_model.cc
  mimo_plant.cc
  model_catalogue.cc
  plant_factory.cc
  reference.cc
  urdf_arm.cc
  urdf_scan.cc
)
armbench_library_name(armbench_scenes scenes)
armbench_include_folder(armbench_scenes scenes PUBLIC)
target_include_directories(armbench_scenes PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(armbench_scenes
  PUBLIC armbench::base armbench::controllers Eigen3::Eigen absl::status absl::statusor absl::strings
  PRIVATE PkgConfig::BULLET64 PkgConfig::MUPARSER PkgConfig::URDFDOM PkgConfig::TINYXML
          absl::cleanup armbench::warnings)
# Bullet headers are double precision only with this define (bullet-float64.pc sets it too).
target_compile_definitions(armbench_scenes PRIVATE BT_USE_DOUBLE_PRECISION)
set_target_properties(armbench_scenes PROPERTIES UNITY_BUILD ON)
