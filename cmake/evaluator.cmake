# evaluator: collision + analytic quality + physics trial per grasp, the project's ground truth;
# evaluate_acronym labels an ACRONYM file with it.
add_library(graspldm_evaluator src/evaluator/grasp_evaluator.cpp)
target_link_libraries(graspldm_evaluator graspldm_sim_physics graspldm_quality graspldm_collision
  Threads::Threads)

add_executable(evaluate_acronym src/tools/evaluate_acronym.cpp)
target_link_libraries(evaluate_acronym graspldm_evaluator graspldm_data graspldm_report
  graspldm_package_paths Threads::Threads)

# Label repeatability, thin parts and real-mesh fidelity of the trial on meshes without labels.
add_executable(evaluate_trials src/tools/evaluate_trials.cpp)
target_link_libraries(evaluate_trials graspldm_evaluator graspldm_grasp_sampler graspldm_report
  graspldm_package_paths Threads::Threads)

graspldm_install(graspldm_evaluator evaluate_acronym evaluate_trials)

if(GRASPLDM_BUILD_BENCHMARKS)
  add_executable(bench_grasp_trial bench/bench_grasp_trial.cpp)
  target_compile_definitions(bench_grasp_trial PRIVATE ${GRASPLDM_TEST_DEFINITIONS})
  target_link_libraries(bench_grasp_trial graspldm_evaluator graspldm_sim_physics graspldm_data
    graspldm_package_paths benchmark::benchmark)
endif()

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_evaluator test/evaluator/test_grasp_evaluator.cpp)
  target_link_libraries(test_evaluator graspldm_evaluator graspldm_data GTest::gtest_main)
  target_compile_definitions(test_evaluator PRIVATE ${GRASPLDM_TEST_DEFINITIONS})
endif()
