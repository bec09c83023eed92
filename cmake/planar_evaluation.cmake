# planar evaluation: predictors (oracle, geometric), the evaluate_planar report (IoU, SGT).

# The non-learned planar predictors: the labels' best rectangle (oracle) and the image-space
# top-down baseline (geometric).
add_library(graspldm_planar_predictor src/planar/planar_predictor.cpp)
target_link_libraries(graspldm_planar_predictor opencv_imgproc opencv_core)

# A predictor over a planar dataset's scenes: rectangle metric, simulated grasp trials, report.
add_library(graspldm_planar_evaluation src/planar/planar_evaluation.cpp)
target_link_libraries(graspldm_planar_evaluation graspldm_planar_predictor graspldm_planar
  graspldm_planar_dataset graspldm_planar_dataset_generator graspldm_report graspldm_core
  yaml-cpp opencv_imgcodecs opencv_imgproc opencv_core)

# evaluate_planar --data DIR --predictor oracle|geometric --out DIR.
add_executable(evaluate_planar src/tools/evaluate_planar.cpp)
target_link_libraries(evaluate_planar graspldm_planar_evaluation graspldm_package_paths
  opencv_imgcodecs)

graspldm_install(graspldm_planar_predictor graspldm_planar_evaluation evaluate_planar)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_planar_eval_predictor test/planar/test_planar_eval_predictor.cpp)
  target_link_libraries(test_planar_eval_predictor graspldm_planar_predictor GTest::gtest_main)

  # End to end on the tiny planar dataset (generated into a temporary folder).
  catkin_add_gtest(test_planar_eval test/planar/test_planar_eval.cpp TIMEOUT 300)
  target_link_libraries(test_planar_eval graspldm_planar_evaluation graspldm_planar_dataset_generator
    opencv_imgcodecs GTest::gtest_main)
  target_compile_definitions(test_planar_eval PRIVATE ${GRASPLDM_TEST_DEFINITIONS}
    GRASPLDM_PACKAGE_DIR="${GRASPLDM_REPO_DIR}")
endif()
