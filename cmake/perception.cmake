# perception: depth → organised cloud → crop → voxel → table RANSAC → object clusters.
add_library(graspldm_perception
  src/perception/depth_to_cloud.cpp
  src/perception/depth_filter.cpp
  src/perception/occlusion_shadow.cpp
  src/perception/object_segmentation.cpp)
target_link_libraries(graspldm_perception ${PCL_COMMON_LIBRARIES} ${PCL_FILTERS_LIBRARIES}
  ${PCL_SEGMENTATION_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
  ${PCL_OCTREE_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${OpenCV_LIBRARIES})

graspldm_install(graspldm_perception)

# The previous implementation: bench_perception's same-run baseline, test_perception's reference.
if(GRASPLDM_BUILD_BENCHMARKS OR CATKIN_ENABLE_TESTING)
  add_library(graspldm_perception_reference STATIC test/perception/reference_perception.cpp)
  set_target_properties(graspldm_perception_reference PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(graspldm_perception_reference graspldm_perception)
endif()

if(GRASPLDM_BUILD_BENCHMARKS)
  add_executable(bench_perception bench/bench_perception.cpp)
  target_link_libraries(bench_perception graspldm_perception graspldm_perception_reference
    graspldm_sim_camera graspldm_core)
endif()

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_perception test/perception/test_perception.cpp)
  target_link_libraries(test_perception graspldm_perception graspldm_perception_reference
    graspldm_sim_camera graspldm_core
    GTest::gtest_main)
endif()

if(CATKIN_ENABLE_TESTING)
  # The current perception core against the previous one (test/perception/reference_perception.h).
  catkin_add_gtest(test_perception_reference test/perception/test_perception_reference.cpp)
  target_link_libraries(test_perception_reference graspldm_perception
    graspldm_perception_reference graspldm_sim_camera graspldm_core GTest::gtest_main)
endif()
