# The package as a whole: its share files (what nodes, tools and launch files find through
# $(find graspldm_ros) or core/package_paths.h), the public headers, and the tests that check
# what is shipped: every config with its parser, and a working install space.
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# The shipped models: what GraspLdm::load reads; the training logs and plots stay in the source.
install(DIRECTORY models/panda models/widowx DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/models
  PATTERN "plots" EXCLUDE
  PATTERN "*.csv" EXCLUDE)
# Tests' launch files run scripts/fuzz_services.py from the source tree; nothing installed runs
# a script, so none is installed.

if(CATKIN_ENABLE_TESTING)
  # Every shipped config (config/, models/) loading with its parser.
  catkin_add_gtest(test_shipped_configs test/config/test_shipped_configs.cpp)
  target_link_libraries(test_shipped_configs graspldm_declutter graspldm_sim_physics
    graspldm_model_training graspldm_dataset_generator graspldm_object_library
    graspldm_planar_dataset_generator graspldm_planar_network GTest::gtest_main)
  target_compile_definitions(test_shipped_configs PRIVATE GRASPLDM_REPO_DIR="${GRASPLDM_REPO_DIR}"
    ${GRASPLDM_TEST_DEFINITIONS})

  # Every tool's --help and bad options, and the docs' ```bash quick-check blocks, run as a user
  # would. Benchmarks are among the tools when GRASPLDM_BUILD_BENCHMARKS is on.
  catkin_add_gtest(test_tool_cli test/tools/test_tool_cli.cpp TIMEOUT 300)
  target_link_libraries(test_tool_cli GTest::gtest_main)
  target_compile_definitions(test_tool_cli PRIVATE GRASPLDM_REPO_DIR="${GRASPLDM_REPO_DIR}"
    GRASPLDM_TOOL_DIR="${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}")
  foreach(tool declutter evaluate_acronym evaluate_generator generate_dataset inspect_assets
      object_library_tool plot_csv sample_grasps train train_critic bench_dataset bench_generation
      bench_generator_service bench_grasp_trial bench_perception
      merge_dataset merge_declutter plot_grasp_maps generate_planar_dataset bench_planar_dataset
      evaluate_planar bench_planar_image_grasps train_planar bench_planar)
    if(TARGET ${tool})
      add_dependencies(test_tool_cli ${tool})
    endif()
  endforeach()
endif()
