# planar evaluation: predictors (oracle, geometric), the evaluate_planar report (IoU, SGT).

# The non-learned planar predictors: the labels' best rectangle (oracle) and the image-space
# top-down baseline (geometric).
add_library(graspldm_planar_predictor src/planar/planar_predictor.cpp)
target_link_libraries(graspldm_planar_predictor opencv_imgproc opencv_core)

graspldm_install(graspldm_planar_predictor)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_planar_eval_predictor test/planar/test_planar_eval_predictor.cpp)
  target_link_libraries(test_planar_eval_predictor graspldm_planar_predictor GTest::gtest_main)
endif()
