# data: ACRONYM HDF5 grasp files, and inspect_assets to look at grippers, meshes and grasp files.
add_library(graspldm_data src/data/acronym_file.cpp src/data/hdf5_util.cpp)
target_link_libraries(graspldm_data graspldm_core ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES})

add_executable(inspect_assets src/tools/inspect_assets.cpp)
target_link_libraries(inspect_assets graspldm_core graspldm_data graspldm_sim_resting
  graspldm_sim_physics)

graspldm_install(graspldm_data inspect_assets)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_data test/data/test_acronym_file.cpp)
  target_link_libraries(test_data graspldm_data ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES} GTest::gtest_main)
  target_compile_definitions(test_data PRIVATE ${GRASPLDM_TEST_DEFINITIONS})
endif()
