# clutter: the clutter-removal benchmark and the pick loop it shares with pick_executor_node:
# declutter metrics, grasp screening, the pick planner, the in-process runner (docs/pick_pipeline.md).

# Declutter records, round-end rules, GSR / DR, results table (no dependencies).
add_library(graspldm_clutter src/clutter/declutter_metrics.cpp)

# Grasp screening before execution (approach, shadow, push, pad depth) and the pick planner
# around it (target order, failure memory, attempt records): declutter + pick_executor_node.
add_library(graspldm_screening src/clutter/grasp_screening.cpp src/clutter/pick_planner.cpp)
target_link_libraries(graspldm_screening graspldm_clutter graspldm_report graspldm_perception
  graspldm_collision graspldm_core yaml-cpp)

# The benchmark (render → noise → perception → grasp source → pick) and its resumable result
# files (CSV, markdown, PNG through graspldm_report).
add_library(graspldm_declutter
  src/clutter/declutter_runner.cpp
  src/clutter/declutter_results.cpp)
target_link_libraries(graspldm_declutter graspldm_screening graspldm_clutter graspldm_pick
  graspldm_perception graspldm_collision graspldm_sim_world graspldm_report yaml-cpp)

# The benchmark's LDM source: generator::GraspGenerator, the generation service's core.
add_library(graspldm_clutter_ldm src/clutter/generator_source.cpp)
target_link_libraries(graspldm_clutter_ldm graspldm_screening graspldm_generator)

# declutter --method baseline | ldm.
add_executable(declutter src/tools/declutter.cpp)
target_link_libraries(declutter graspldm_declutter graspldm_clutter_ldm graspldm_model
  graspldm_package_paths)

# merge_declutter --out DIR SHARD...: the shard folders of declutter --shard K/N as one run.
add_executable(merge_declutter src/tools/merge_declutter.cpp)
target_link_libraries(merge_declutter graspldm_declutter)

graspldm_install(graspldm_clutter graspldm_screening graspldm_declutter graspldm_clutter_ldm
  declutter merge_declutter)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_declutter test/clutter/test_declutter_metrics.cpp
    test/clutter/test_declutter_runner.cpp test/clutter/test_grasp_screening.cpp
    test/clutter/test_pick_planner.cpp test/clutter/test_declutter_shards.cpp)
  target_link_libraries(test_declutter graspldm_declutter graspldm_clutter graspldm_report
    GTest::gtest_main)
  add_dependencies(test_declutter declutter)
  target_compile_definitions(test_declutter PRIVATE ${GRASPLDM_TEST_DEFINITIONS}
    GRASPLDM_DECLUTTER="$<TARGET_FILE:declutter>")

  # Same seed and request: the benchmark's source and the service's core give the same grasps.
  catkin_add_gtest(test_generator_source test/clutter/test_generator_source.cpp)
  target_link_libraries(test_generator_source graspldm_clutter_ldm graspldm_declutter
    GTest::gtest_main)
  target_compile_definitions(test_generator_source PRIVATE ${GRASPLDM_TEST_DEFINITIONS}
    GRASPLDM_MODEL_DIR="${GRASPLDM_REPO_DIR}/models/panda")
endif()
