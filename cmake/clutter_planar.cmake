# clutter_planar: the planar grasp networks as the pick planner's grasp source (declutter
# --method planar, sim_pick.launch method:=planar; docs/pick_pipeline.md): one detection per
# top-down image, grasps assigned to the cluster their TCP lies on (clutter/grasp_assignment.h,
# header-only, also pick_executor_node's). After clutter.cmake and planar_node.cmake.
# Dense candidates of a grasp-map network (planar/planar_candidates.h): the benchmark's source
# and planar_grasp_node ~candidates dense.
add_library(graspldm_planar_candidates src/planar/planar_candidates.cpp)
target_link_libraries(graspldm_planar_candidates graspldm_planar_image_grasps
  graspldm_planar_network graspldm_planar_dataset)
target_link_libraries(planar_grasp_node graspldm_planar_candidates)

add_library(graspldm_clutter_planar src/clutter/planar_source.cpp)
target_link_libraries(graspldm_clutter_planar graspldm_screening graspldm_planar_image_grasps)
target_link_libraries(declutter graspldm_clutter_planar graspldm_planar_candidates)

graspldm_install(graspldm_planar_candidates graspldm_clutter_planar)

if(CATKIN_ENABLE_TESTING)
  # Grasp-to-cluster assignment, the top camera, and a packed round of declutter --method
  # planar with the shipped GG-CNN2.
  catkin_add_gtest(test_planar_source test/clutter/test_planar_source.cpp)
  target_link_libraries(test_planar_source graspldm_clutter_planar graspldm_planar_candidates
    graspldm_declutter graspldm_report GTest::gtest_main)
  add_dependencies(test_planar_source declutter)
  target_compile_definitions(test_planar_source PRIVATE ${GRASPLDM_TEST_DEFINITIONS}
    GRASPLDM_DECLUTTER="$<TARGET_FILE:declutter>"
    GRASPLDM_PLANAR_MODEL_DIR="${GRASPLDM_REPO_DIR}/models/planar/ggcnn2_panda")

  # sim_pick.launch method:=planar: one short packed round through planar_grasp_node.
  add_rostest(test/launch/sim_pick_planar.test DEPENDENCIES test_sim_pick planar_grasp_node
    pick_executor_node sim_world_node perception_node)
  add_rostest(test/launch/sim_pick_planar_widowx.test DEPENDENCIES test_sim_pick planar_grasp_node
    pick_executor_node sim_world_node perception_node)
endif()
