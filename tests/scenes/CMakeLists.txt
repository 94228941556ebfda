# Physics: Bullet against energy, an independent Lagrangian model and Newton–Euler.
armbench_test(armbench_physics_test
  SOURCES
    arm_dynamics_test.cc
    bullet_arm_test.cc
    urdf_arm_test.cc
  LIBS armbench::scenes PkgConfig::BULLET64)
target_compile_definitions(armbench_physics_test PRIVATE BT_USE_DOUBLE_PRECISION)

armbench_test(armbench_scenes_test
  SOURCES
    expression_test.cc
    fault_model_test.cc
    mimo_plant_test.cc
    model_catalogue_test.cc
    presets_test.cc
    reference_test.cc
  LIBS armbench::scenes)
