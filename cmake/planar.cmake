# planar: top-down grasp rectangles, ground-truth grasp maps (binary / soft / strong Gaussian),
# the rectangle-IoU metric and the Jacquard file layout. ROS-free (docs/planar.md).
add_library(graspldm_planar
  src/planar/rectangle_metric.cpp)
target_link_libraries(graspldm_planar ${OpenCV_LIBRARIES})

graspldm_install(graspldm_planar)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_rectangle_metric test/planar/test_rectangle_metric.cpp)
  target_link_libraries(test_rectangle_metric graspldm_planar GTest::gtest_main)
endif()
