# core: grasp representations, gripper models from URDF, triangle meshes, their diagnosis and repair
# (qhull for the hull volume); the header-only strict config reader, the command-line parser
# (CLI11) and number helpers, a worker pool. ROS-free.
add_library(graspldm_core
  src/core/grasp.cpp
  src/core/gripper_model.cpp
  src/core/gripper_mapping.cpp
  src/core/mesh.cpp
  src/core/mesh_diagnosis.cpp
  src/core/mesh_repair.cpp
  src/core/mesh_primitives.cpp
  src/core/mesh_roots.cpp
  src/core/cli.cpp
  src/core/user_cache.cpp
  src/core/shard.cpp)
target_link_libraries(graspldm_core ${urdfdom_LIBRARIES} assimp::assimp CLI11::CLI11 Qhull::qhull_r)

# package paths: the share directory at run time ($GRASPLDM_PACKAGE_DIR or rospack), for every
# node and tool; its own library so that graspldm_core does not link roslib.
add_library(graspldm_package_paths src/core/package_paths.cpp)
target_link_libraries(graspldm_package_paths ${roslib_LIBRARIES})

graspldm_install(graspldm_core graspldm_package_paths)

if(CATKIN_ENABLE_TESTING)
  # gtest without a ROS master: one executable per library keeps link times short.
  catkin_add_gtest(test_core
    test/core/test_grasp.cpp
    test/core/test_gripper_model.cpp
    test/core/test_gripper_mapping.cpp
    test/core/test_mesh.cpp
    test/core/test_mesh_diagnosis.cpp
    test/core/test_mesh_repair.cpp
    test/core/test_mesh_primitives.cpp
    test/core/test_mesh_roots.cpp
    test/core/test_cli.cpp
    test/core/test_worker_pool.cpp
    test/core/test_user_cache.cpp
    test/core/test_shard.cpp)
  target_link_libraries(test_core graspldm_core graspldm_data GTest::gtest_main)
  target_compile_definitions(test_core PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_package_paths test/core/test_package_paths.cpp)
  target_link_libraries(test_package_paths graspldm_package_paths GTest::gtest_main)

  catkin_add_gtest(test_config_parsing test/core/test_config_parsing.cpp)
  target_link_libraries(test_config_parsing yaml-cpp GTest::gtest_main)
endif()
