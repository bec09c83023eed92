# quality: finger-pad contacts, L1 grasp wrench space (qhull), analytic metrics
# (docs/evaluation.md); collision: FCL checks of the gripper against meshes, table, clouds.
add_library(graspldm_quality
  src/quality/contacts.cpp
  src/quality/grasp_wrench_space.cpp
  src/quality/wrench_hull_fast.cpp
  src/quality/grasp_quality.cpp)
target_link_libraries(graspldm_quality Qhull::qhull_r)

add_library(graspldm_collision src/quality/gripper_collision.cpp)
target_include_directories(graspldm_collision SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(graspldm_collision graspldm_core fcl ${OCTOMAP_LIBRARIES} Threads::Threads)

graspldm_install(graspldm_quality graspldm_collision)

if(GRASPLDM_BUILD_BENCHMARKS)
  add_executable(bench_grasp_quality bench/bench_grasp_quality.cpp)
  target_link_libraries(bench_grasp_quality graspldm_quality graspldm_core benchmark::benchmark)

  add_executable(bench_gripper_collision bench/bench_gripper_collision.cpp)
  target_compile_definitions(bench_gripper_collision PRIVATE ${GRASPLDM_TEST_DEFINITIONS})
  target_link_libraries(bench_gripper_collision graspldm_collision graspldm_data
    graspldm_package_paths benchmark::benchmark)
endif()

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_quality test/quality/test_grasp_quality.cpp)
  target_link_libraries(test_quality graspldm_quality graspldm_core GTest::gtest_main)
  target_compile_definitions(test_quality PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_gripper_collision test/quality/test_gripper_collision.cpp)
  target_link_libraries(test_gripper_collision graspldm_collision graspldm_data GTest::gtest_main)
  target_compile_definitions(test_gripper_collision PRIVATE ${GRASPLDM_TEST_DEFINITIONS})
endif()
