# planar: top-down grasp rectangles, ground-truth grasp maps (binary / soft / strong Gaussian),
# the rectangle-IoU metric and the Jacquard file layout. ROS-free (docs/planar.md).
add_library(graspldm_planar
  src/planar/rectangle_metric.cpp
  src/planar/grasp_maps.cpp
  src/planar/jacquard_io.cpp
  src/planar/grasp_map_figure.cpp)
target_link_libraries(graspldm_planar ${OpenCV_LIBRARIES} yaml-cpp)

# plot_grasp_maps: one scene's binary / soft / strong maps per bin as a PNG figure.
add_executable(plot_grasp_maps src/tools/plot_grasp_maps.cpp)
# (graspldm_planar_dataset: the dataset reader, cmake/planar_dataset.cmake)
target_link_libraries(plot_grasp_maps graspldm_planar graspldm_planar_dataset graspldm_core)

graspldm_install(graspldm_planar plot_grasp_maps)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_rectangle_metric test/planar/test_rectangle_metric.cpp)
  target_link_libraries(test_rectangle_metric graspldm_planar GTest::gtest_main)
  catkin_add_gtest(test_grasp_maps test/planar/test_grasp_maps.cpp)
  target_link_libraries(test_grasp_maps graspldm_planar GTest::gtest_main)
  # The round trip writes and reads TIFF / PNG files with OpenCV.
  catkin_add_gtest(test_jacquard_io test/planar/test_jacquard_io.cpp)
  target_link_libraries(test_jacquard_io graspldm_planar GTest::gtest_main)
  catkin_add_gtest(test_grasp_maps_figure test/planar/test_grasp_maps_figure.cpp)
  target_link_libraries(test_grasp_maps_figure graspldm_planar GTest::gtest_main)
endif()
