# planar dataset: top-down depth images of one object on the table, labelled by Bullet grasp
# trials, and the simulated grasp trials (SGT) that score planar predictions (docs/planar.md).

# planar dataset core: the stored view and its pixel <-> world / rectangle <-> top-down grasp
# conversions, the planar grasp trial (FCL approach check + Bullet), the dataset files + reader.
add_library(graspldm_planar_dataset
  src/planar/planar_view.cpp
  src/planar/planar_trial.cpp
  src/planar/planar_dataset.cpp)
target_include_directories(graspldm_planar_dataset PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(graspldm_planar_dataset graspldm_sim_physics graspldm_sim_camera
  graspldm_collision graspldm_dataset_io graspldm_data graspldm_core ${OpenCV_LIBRARIES} ${HDF5_CXX_LIBRARIES}
  ${HDF5_LIBRARIES})

# planar dataset generator: objects -> scenes -> candidates -> trials -> scenes/<name>.h5.
add_library(graspldm_planar_dataset_generator src/planar/planar_dataset_generator.cpp)
target_link_libraries(graspldm_planar_dataset_generator graspldm_planar_dataset
  graspldm_object_library graspldm_grasp_sampler graspldm_sim_world graspldm_sim_resting
  graspldm_report yaml-cpp Threads::Threads)

# generate_planar_dataset --config FILE --out DIR [--jobs N] [--limit N] [--object-root D].
add_executable(generate_planar_dataset src/tools/generate_planar_dataset.cpp)
target_link_libraries(generate_planar_dataset graspldm_planar_dataset_generator
  graspldm_package_paths)

graspldm_install(graspldm_planar_dataset graspldm_planar_dataset_generator
  generate_planar_dataset)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_planar_view test/planar/test_planar_view.cpp)
  target_link_libraries(test_planar_view graspldm_planar_dataset GTest::gtest_main)
  target_compile_definitions(test_planar_view PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_planar_dataset test/planar/test_planar_dataset.cpp)
  target_link_libraries(test_planar_dataset graspldm_planar_dataset_generator GTest::gtest_main)
  target_compile_definitions(test_planar_dataset PRIVATE ${GRASPLDM_TEST_DEFINITIONS}
    GRASPLDM_PACKAGE_DIR="${GRASPLDM_REPO_DIR}")
endif()

if(GRASPLDM_BUILD_BENCHMARKS)
  # bench_planar_dataset: CPU s per image per stage, one object per family (printed table).
  add_executable(bench_planar_dataset bench/bench_planar_dataset.cpp)
  target_link_libraries(bench_planar_dataset graspldm_planar_dataset_generator
    graspldm_package_paths)
endif()
