# pick targets (see CMakeLists.txt); tests inside if(CATKIN_ENABLE_TESTING).

# pick: a free-floating gripper as Bullet bodies and the VGN/GIGA pick protocol in a SimWorld.
# The gripper builder lives in sim_physics: the grasp trial builds its shapes with it too.
target_sources(graspldm_sim_physics PRIVATE src/sim/gripper_bodies.cpp)
add_library(graspldm_pick src/sim/pick_execution.cpp)
target_link_libraries(graspldm_pick graspldm_sim_world graspldm_core ${BULLET_LIBRARIES} yaml-cpp)

# sim_world_node (CMakeLists.txt) serves ~execute_grasp with it.
target_link_libraries(sim_world_node graspldm_pick)

# clutter: declutter records, round-end rules, GSR / DR, results table (no dependencies).
add_library(graspldm_clutter src/clutter/declutter_metrics.cpp)

# Grasp screening before execution (approach, shadow, push, pad depth) and the pick planner
# around it (target order, failure memory, attempt records): declutter + pick_executor_node.
add_library(graspldm_screening src/clutter/grasp_screening.cpp src/clutter/pick_planner.cpp)
target_link_libraries(graspldm_screening graspldm_clutter graspldm_report graspldm_perception
  graspldm_collision graspldm_core yaml-cpp)

# declutter: the in-process benchmark (render → noise → perception → grasp source → pick) and
# its resumable result files (CSV, markdown, PNG through graspldm_report).
add_library(graspldm_declutter
  src/clutter/declutter_runner.cpp
  src/clutter/declutter_results.cpp)
target_link_libraries(graspldm_declutter graspldm_screening graspldm_clutter graspldm_pick graspldm_perception
  graspldm_collision graspldm_sim_world graspldm_report yaml-cpp)

# declutter CLI: --method baseline always; --method ldm once graspldm_model exists.
add_executable(declutter src/tools/declutter.cpp)
target_compile_definitions(declutter PRIVATE GRASPLDM_PACKAGE_DIR="${GRASPLDM_REPO_DIR}")
target_link_libraries(declutter graspldm_declutter)
if(TARGET graspldm_generator)
  # The benchmark's LDM source: generator::GraspGenerator, the generation service's core.
  add_library(graspldm_clutter_ldm src/clutter/generator_source.cpp)
  target_link_libraries(graspldm_clutter_ldm graspldm_screening graspldm_generator)
  target_compile_definitions(declutter PRIVATE GRASPLDM_DECLUTTER_WITH_MODEL=1)
  target_link_libraries(declutter graspldm_clutter_ldm)
  install(TARGETS graspldm_clutter_ldm
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endif()

install(TARGETS graspldm_pick graspldm_clutter graspldm_declutter declutter
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_pick_execution test/sim/test_pick_execution.cpp)
  target_link_libraries(test_pick_execution graspldm_pick graspldm_sim_world GTest::gtest_main)
  target_compile_definitions(test_pick_execution PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_declutter test/clutter/test_declutter_metrics.cpp
    test/clutter/test_declutter_runner.cpp test/clutter/test_grasp_screening.cpp
    test/clutter/test_pick_planner.cpp)
  target_link_libraries(test_declutter graspldm_declutter graspldm_clutter graspldm_report
    GTest::gtest_main)
  add_dependencies(test_declutter declutter)
  target_compile_definitions(test_declutter PRIVATE ${GRASPLDM_TEST_DEFINITIONS}
    GRASPLDM_DECLUTTER="$<TARGET_FILE:declutter>")

  if(TARGET graspldm_clutter_ldm)
    # Same seed and request: the benchmark's source and the service's core give the same grasps.
    catkin_add_gtest(test_generator_source test/clutter/test_generator_source.cpp)
    target_link_libraries(test_generator_source graspldm_clutter_ldm graspldm_declutter GTest::gtest_main)
    target_compile_definitions(test_generator_source PRIVATE ${GRASPLDM_TEST_DEFINITIONS}
      GRASPLDM_MODEL_DIR="${GRASPLDM_MODEL_DIR}")
  endif()
endif()
