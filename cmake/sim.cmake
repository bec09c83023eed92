# sim: the pinhole camera, depth renderer and noise (docs/simulation.md); Bullet shapes, the
# free-floating gripper bodies and the grasp trial; the table-top world; the pick protocol.
add_library(graspldm_sim_camera
  src/sim/pinhole_camera.cpp
  src/sim/depth_renderer.cpp
  src/sim/depth_noise.cpp)
target_link_libraries(graspldm_sim_camera ${OpenCV_LIBRARIES})

# Shapes for meshes (hull / HACD, cached), the gripper as Bullet bodies (the grasp trial builds
# its shapes with it too) and the grasp trial.
add_library(graspldm_sim_physics
  src/sim/collision_shapes.cpp
  src/sim/shape_cache.cpp
  src/sim/gripper_bodies.cpp
  src/sim/grasp_trial.cpp)
target_link_libraries(graspldm_sim_physics graspldm_core graspldm_collision ${BULLET_HACD_LIBRARY}
  ${BULLET_LIBRARIES} yaml-cpp)

# Resting poses on the table from the convex hull (qhull); no Bullet, so inspect_assets links it.
add_library(graspldm_sim_resting src/sim/resting_poses.cpp)
target_link_libraries(graspldm_sim_resting graspldm_core Qhull::qhull_r)

# Table + objects in Bullet, VGN/GIGA scenes, object sets (YAML), depth rendering.
add_library(graspldm_sim_world
  src/sim/object_set.cpp
  src/sim/scene_builder.cpp
  src/sim/sim_world.cpp)
target_link_libraries(graspldm_sim_world graspldm_sim_physics graspldm_sim_camera
  graspldm_sim_resting graspldm_core ${BULLET_LIBRARIES} yaml-cpp)

# The VGN/GIGA pick protocol with the free-floating gripper in a SimWorld.
add_library(graspldm_pick src/sim/pick_execution.cpp)
target_link_libraries(graspldm_pick graspldm_sim_world graspldm_core ${BULLET_LIBRARIES} yaml-cpp)

graspldm_install(graspldm_sim_camera graspldm_sim_physics graspldm_sim_resting graspldm_sim_world
  graspldm_pick)

if(GRASPLDM_BUILD_BENCHMARKS)
  add_executable(bench_depth_renderer bench/bench_depth_renderer.cpp)
  target_link_libraries(bench_depth_renderer graspldm_sim_camera graspldm_core benchmark::benchmark)
endif()

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_sim_camera test/sim/test_depth_renderer.cpp)
  target_link_libraries(test_sim_camera graspldm_sim_camera graspldm_core GTest::gtest_main)

  catkin_add_gtest(test_sim_physics test/sim/test_grasp_trial.cpp test/sim/test_scene_builder.cpp)
  target_link_libraries(test_sim_physics graspldm_sim_world graspldm_sim_physics graspldm_data
    GTest::gtest_main)
  target_compile_definitions(test_sim_physics PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_shape_cache test/sim/test_shape_cache.cpp)
  target_link_libraries(test_shape_cache graspldm_sim_physics GTest::gtest_main)

  catkin_add_gtest(test_mesh_import test/sim/test_resting_poses.cpp test/sim/test_mesh_import.cpp)
  target_link_libraries(test_mesh_import graspldm_sim_world GTest::gtest_main)
  target_compile_definitions(test_mesh_import PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_object_set test/sim/test_object_set.cpp)
  target_link_libraries(test_object_set graspldm_sim_world GTest::gtest_main)
  target_compile_definitions(test_object_set PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_pick_execution test/sim/test_pick_execution.cpp)
  target_link_libraries(test_pick_execution graspldm_pick graspldm_sim_world GTest::gtest_main)
  target_compile_definitions(test_pick_execution PRIVATE ${GRASPLDM_TEST_DEFINITIONS})
endif()
