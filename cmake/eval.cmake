# eval: declutter metrics, grasp screening and the in-process declutter benchmark
# (docs/evaluation.md).

# Declutter records, round-end rules, GSR / DR, results table (no dependencies).
add_library(graspldm_eval src/eval/declutter_metrics.cpp)

# Grasp screening before execution (approach, shadow, push, pad depth): declutter + pick_executor_node.
add_library(graspldm_screening src/eval/grasp_screening.cpp)
target_link_libraries(graspldm_screening graspldm_perception graspldm_collision graspldm_core)

# The benchmark (render → noise → perception → grasp source → pick) and its resumable result
# files (CSV, markdown, PNG through graspldm_report).
add_library(graspldm_declutter
  src/eval/declutter_runner.cpp
  src/eval/declutter_results.cpp)
target_link_libraries(graspldm_declutter graspldm_screening graspldm_eval graspldm_pick graspldm_perception
  graspldm_collision graspldm_sim_world graspldm_report yaml-cpp)

# declutter --method baseline | ldm.
add_executable(declutter src/tools/declutter.cpp)
target_link_libraries(declutter graspldm_declutter graspldm_model graspldm_package_paths)

graspldm_install(graspldm_eval graspldm_screening graspldm_declutter declutter)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_declutter test/eval/test_declutter_metrics.cpp
    test/eval/test_declutter_runner.cpp test/eval/test_grasp_screening.cpp)
  target_link_libraries(test_declutter graspldm_declutter graspldm_eval graspldm_report
    GTest::gtest_main)
  add_dependencies(test_declutter declutter)
  target_compile_definitions(test_declutter PRIVATE ${GRASPLDM_TEST_DEFINITIONS}
    GRASPLDM_DECLUTTER="$<TARGET_FILE:declutter>")
endif()
