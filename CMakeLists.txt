cmake_minimum_required(VERSION 3.16)
project(graspldm_ros C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Warnings apply to project code only: third-party headers are included as SYSTEM below.
add_compile_options(-Wall -Wextra)

set(GRASPLDM_CATKIN_DEPS
  roscpp roslib std_msgs geometry_msgs sensor_msgs visualization_msgs tf2 tf2_ros tf2_eigen
  image_transport cv_bridge message_filters message_generation)
find_package(catkin REQUIRED COMPONENTS ${GRASPLDM_CATKIN_DEPS})
find_package(Eigen3 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(assimp REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
find_package(benchmark REQUIRED)
find_package(Qhull REQUIRED)
find_package(fcl REQUIRED)
find_package(octomap REQUIRED)
find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)  # header-only; only src/core/cli.cpp includes it
# CMake's FindBullet (absolute paths); HACD from libbullet-extras-dev is not in BULLET_LIBRARIES.
find_package(Bullet REQUIRED)
find_library(BULLET_HACD_LIBRARY NAMES HACD REQUIRED)
# Component variables, not PCL_LIBRARIES: that one drags in ~40 VTK libraries.
find_package(PCL REQUIRED COMPONENTS common filters segmentation search kdtree octree sample_consensus)

add_message_files(FILES Grasp.msg GraspArray.msg GraspEvaluation.msg DetectedObject.msg
  DetectedObjects.msg)
add_service_files(FILES GenerateGrasps.srv EvaluateGrasps.srv ResetScene.srv RemoveObject.srv ExecuteGrasp.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs sensor_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES graspldm_core graspldm_data graspldm_quality graspldm_collision graspldm_sim_camera
    graspldm_sim_physics graspldm_sim_world graspldm_evaluator graspldm_perception
    graspldm_ros_conversions
  CATKIN_DEPENDS roscpp roslib std_msgs geometry_msgs sensor_msgs visualization_msgs tf2 tf2_ros
                 tf2_eigen image_transport cv_bridge message_filters message_runtime
  DEPENDS EIGEN3 OpenCV)

include_directories(include)
include_directories(SYSTEM ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS}
                    ${HDF5_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS}
                    ${BULLET_INCLUDE_DIRS})

# The repository behind the workspace's links (scripts/build.sh): shared/ sits beside it.
get_filename_component(GRASPLDM_PACKAGE_XML "${PROJECT_SOURCE_DIR}/package.xml" REALPATH)
get_filename_component(GRASPLDM_REPO_DIR "${GRASPLDM_PACKAGE_XML}" DIRECTORY)
get_filename_component(GRASPLDM_DEFAULT_SHARED_DIR "${GRASPLDM_REPO_DIR}/../shared" ABSOLUTE)
set(GRASPLDM_SHARED_DIR "${GRASPLDM_DEFAULT_SHARED_DIR}" CACHE PATH "The project's shared/ folder")
# Tests and benchmarks find the shared data and the URDFs through these definitions.
set(GRASPLDM_TEST_DEFINITIONS
  GRASPLDM_SHARED_DIR="${GRASPLDM_SHARED_DIR}"
  GRASPLDM_URDF_DIR="${GRASPLDM_REPO_DIR}/urdf")

# ---- ROS-free core libraries ---------------------------------------------------------------
# core: grasp representations, gripper models from URDF, triangle meshes.
add_library(graspldm_core
  src/core/grasp.cpp
  src/core/gripper_model.cpp
  src/core/gripper_mapping.cpp
  src/core/mesh.cpp
  src/core/mesh_primitives.cpp
  src/core/mesh_roots.cpp
  src/core/cli.cpp)
target_link_libraries(graspldm_core ${urdfdom_LIBRARIES} assimp::assimp CLI11::CLI11)

# data: ACRONYM HDF5 grasp files.
add_library(graspldm_data src/data/acronym_file.cpp src/data/hdf5_util.cpp)
target_link_libraries(graspldm_data graspldm_core ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES})

# quality: finger-pad contacts, L1 grasp wrench space (qhull), analytic metrics (DESIGN.md §6).
add_library(graspldm_quality
  src/quality/contacts.cpp
  src/quality/grasp_wrench_space.cpp
  src/quality/wrench_hull_fast.cpp
  src/quality/grasp_quality.cpp)
target_link_libraries(graspldm_quality Qhull::qhull_r)

# collision: FCL checks of the gripper against meshes, the table and point clouds.
add_library(graspldm_collision src/quality/gripper_collision.cpp)
target_include_directories(graspldm_collision SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(graspldm_collision graspldm_core fcl ${OCTOMAP_LIBRARIES} Threads::Threads)

# sim camera: pinhole model, z-buffer depth renderer, depth noise models (DESIGN.md §9).
add_library(graspldm_sim_camera
  src/sim/pinhole_camera.cpp
  src/sim/depth_renderer.cpp
  src/sim/depth_noise.cpp)
target_link_libraries(graspldm_sim_camera ${OpenCV_LIBRARIES})

# sim physics: Bullet shapes for meshes (hull / HACD, cached) and the grasp trial (DESIGN.md §5).
add_library(graspldm_sim_physics
  src/sim/collision_shapes.cpp
  src/sim/grasp_trial.cpp)
target_link_libraries(graspldm_sim_physics graspldm_core ${BULLET_HACD_LIBRARY} ${BULLET_LIBRARIES}
  yaml-cpp)

# sim world: table + objects in Bullet, VGN/GIGA scenes, depth rendering (DESIGN.md §9).
add_library(graspldm_sim_world
  src/sim/scene_builder.cpp
  src/sim/sim_world.cpp)
target_link_libraries(graspldm_sim_world graspldm_sim_physics graspldm_sim_camera graspldm_core
  ${BULLET_LIBRARIES})

# evaluator: collision + analytic quality + physics trial per grasp, the project's ground truth.
add_library(graspldm_evaluator src/evaluator/grasp_evaluator.cpp)
target_link_libraries(graspldm_evaluator graspldm_sim_physics graspldm_quality graspldm_collision
  Threads::Threads)

# perception: depth → organised cloud → crop → voxel → table RANSAC → object clusters.
add_library(graspldm_perception
  src/perception/depth_to_cloud.cpp
  src/perception/depth_filter.cpp
  src/perception/occlusion_shadow.cpp
  src/perception/object_segmentation.cpp)
target_link_libraries(graspldm_perception ${PCL_COMMON_LIBRARIES} ${PCL_FILTERS_LIBRARIES}
  ${PCL_SEGMENTATION_LIBRARIES} ${PCL_SEARCH_LIBRARIES} ${PCL_KDTREE_LIBRARIES}
  ${PCL_OCTREE_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${OpenCV_LIBRARIES})

# ---- ROS glue ------------------------------------------------------------------------------
add_library(graspldm_ros_conversions
  src/ros/grasp_msg_conversions.cpp
  src/ros/cloud_conversions.cpp
  src/ros/node_params.cpp)
add_dependencies(graspldm_ros_conversions ${PROJECT_NAME}_generate_messages_cpp)
target_link_libraries(graspldm_ros_conversions graspldm_core ${catkin_LIBRARIES})

# ---- nodes: message conversion, parameters and calls into the core only ---------------------
add_executable(perception_node src/nodes/perception_node.cpp)
add_dependencies(perception_node ${PROJECT_NAME}_generate_messages_cpp)
target_link_libraries(perception_node graspldm_perception graspldm_ros_conversions ${catkin_LIBRARIES})

add_executable(sim_world_node src/nodes/sim_world_node.cpp)
add_dependencies(sim_world_node ${PROJECT_NAME}_generate_messages_cpp)
target_link_libraries(sim_world_node graspldm_sim_world graspldm_ros_conversions ${catkin_LIBRARIES})

add_executable(evaluator_node src/nodes/evaluator_node.cpp)
add_dependencies(evaluator_node ${PROJECT_NAME}_generate_messages_cpp)
target_link_libraries(evaluator_node graspldm_evaluator graspldm_ros_conversions ${catkin_LIBRARIES})

# ---- tools ---------------------------------------------------------------------------------
add_executable(inspect_assets src/tools/inspect_assets.cpp)
target_link_libraries(inspect_assets graspldm_core graspldm_data)
add_executable(evaluate_acronym src/tools/evaluate_acronym.cpp)
target_compile_definitions(evaluate_acronym PRIVATE GRASPLDM_URDF_DIR="${GRASPLDM_REPO_DIR}/urdf")
target_link_libraries(evaluate_acronym graspldm_evaluator graspldm_data graspldm_report Threads::Threads)

# ---- benchmarks (Google Benchmark; run by hand, never timed inside a test) ------------------
add_executable(bench_depth_renderer bench/bench_depth_renderer.cpp)
target_link_libraries(bench_depth_renderer graspldm_sim_camera graspldm_core benchmark::benchmark)
add_executable(bench_grasp_quality bench/bench_grasp_quality.cpp)
target_link_libraries(bench_grasp_quality graspldm_quality graspldm_core benchmark::benchmark)

add_executable(bench_gripper_collision bench/bench_gripper_collision.cpp)
target_compile_definitions(bench_gripper_collision PRIVATE ${GRASPLDM_TEST_DEFINITIONS})
target_link_libraries(bench_gripper_collision graspldm_collision graspldm_data benchmark::benchmark)

add_executable(bench_perception bench/bench_perception.cpp)
target_link_libraries(bench_perception graspldm_perception graspldm_sim_camera graspldm_core)

add_executable(bench_grasp_trial bench/bench_grasp_trial.cpp)
target_compile_definitions(bench_grasp_trial PRIVATE ${GRASPLDM_TEST_DEFINITIONS})
target_link_libraries(bench_grasp_trial graspldm_evaluator graspldm_sim_physics graspldm_data benchmark::benchmark)

install(TARGETS graspldm_core graspldm_data graspldm_quality graspldm_collision graspldm_perception graspldm_sim_camera graspldm_ros_conversions
  graspldm_sim_physics graspldm_sim_world graspldm_evaluator
  inspect_assets evaluate_acronym perception_node sim_world_node evaluator_node
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---- tests ---------------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)

  # gtest without a ROS master: one executable per library keeps link times short.
  catkin_add_gtest(test_core
    test/core/test_grasp.cpp
    test/core/test_gripper_model.cpp
    test/core/test_gripper_mapping.cpp
    test/core/test_mesh.cpp
    test/core/test_mesh_primitives.cpp
    test/core/test_mesh_roots.cpp
    test/core/test_cli.cpp
    test/core/test_worker_pool.cpp)
  target_link_libraries(test_core graspldm_core graspldm_data GTest::gtest_main)
  target_compile_definitions(test_core PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_data test/data/test_acronym_file.cpp)
  target_link_libraries(test_data graspldm_data ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES} GTest::gtest_main)
  target_compile_definitions(test_data PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_quality test/quality/test_grasp_quality.cpp)
  target_link_libraries(test_quality graspldm_quality graspldm_core GTest::gtest_main)
  target_compile_definitions(test_quality PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_gripper_collision test/quality/test_gripper_collision.cpp)
  target_link_libraries(test_gripper_collision graspldm_collision graspldm_data GTest::gtest_main)
  target_compile_definitions(test_gripper_collision PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_perception test/perception/test_perception.cpp)
  target_link_libraries(test_perception graspldm_perception graspldm_sim_camera graspldm_core
    GTest::gtest_main)
  add_rostest_gtest(test_perception_node test/launch/perception_node.test
    test/ros/test_perception_node.cpp)
  add_dependencies(test_perception_node ${PROJECT_NAME}_generate_messages_cpp perception_node
    sim_world_node)
  target_link_libraries(test_perception_node graspldm_ros_conversions ${catkin_LIBRARIES})
  add_rostest(test/launch/bag_regression.test DEPENDENCIES test_perception_node perception_node)
  add_rostest(test/launch/rviz_pipeline.test DEPENDENCIES perception_node)

  catkin_add_gtest(test_sim_physics test/sim/test_grasp_trial.cpp test/sim/test_scene_builder.cpp)
  target_link_libraries(test_sim_physics graspldm_sim_world graspldm_sim_physics graspldm_data
    GTest::gtest_main)
  target_compile_definitions(test_sim_physics PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_evaluator test/evaluator/test_grasp_evaluator.cpp)
  target_link_libraries(test_evaluator graspldm_evaluator graspldm_data GTest::gtest_main)
  target_compile_definitions(test_evaluator PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_sim_camera test/sim/test_depth_renderer.cpp)
  target_link_libraries(test_sim_camera graspldm_sim_camera graspldm_core GTest::gtest_main)

  catkin_add_gtest(test_ros_conversions test/ros/test_grasp_msg_conversions.cpp
    test/ros/test_cloud_conversions.cpp test/ros/test_node_params.cpp)
  target_link_libraries(test_ros_conversions graspldm_ros_conversions GTest::gtest_main)

  # The cloud reader parses bytes straight from requests: its tests also run built with
  # AddressSanitizer and UBSan, where any stray read or undefined behaviour aborts the test.
  catkin_add_gtest(test_cloud_reader_sanitized test/ros/test_cloud_conversions.cpp
    src/ros/cloud_conversions.cpp
  src/ros/node_params.cpp)
  # -fno-sanitize=alignment: sensor_msgs' PointCloud2Iterator, which the tests use to build
  # padded float64 clouds, binds references to unaligned doubles; the reader itself memcpy's.
  target_compile_options(test_cloud_reader_sanitized PRIVATE -O1 -fno-omit-frame-pointer
    -fsanitize=address,undefined -fno-sanitize=alignment -fno-sanitize-recover=all)
  target_link_options(test_cloud_reader_sanitized PRIVATE -fsanitize=address,undefined)
  target_link_libraries(test_cloud_reader_sanitized GTest::gtest_main ${catkin_LIBRARIES})

  # rostest: robot_state_publisher with each URDF, finger frames checked in tf.
  add_rostest_gtest(test_gripper_tf test/launch/gripper_tf_panda.test test/ros/test_gripper_tf.cpp)
  target_link_libraries(test_gripper_tf ${catkin_LIBRARIES})
  add_rostest(test/launch/gripper_tf_widowx.test DEPENDENCIES test_gripper_tf)

  add_rostest_gtest(test_sim_world_node test/launch/sim_world.test test/ros/test_sim_world_node.cpp)
  add_dependencies(test_sim_world_node ${PROJECT_NAME}_generate_messages_cpp sim_world_node)
  target_link_libraries(test_sim_world_node ${catkin_LIBRARIES})

  add_rostest_gtest(test_evaluator_node test/launch/evaluator_node.test
    test/ros/test_evaluator_node.cpp)
  add_dependencies(test_evaluator_node ${PROJECT_NAME}_generate_messages_cpp evaluator_node)
  target_link_libraries(test_evaluator_node graspldm_ros_conversions graspldm_data ${catkin_LIBRARIES})
  target_compile_definitions(test_evaluator_node PRIVATE ${GRASPLDM_TEST_DEFINITIONS})
  add_rostest(test/launch/evaluator_world.test DEPENDENCIES test_evaluator_node sim_world_node)
  # A few hundred hostile requests (scripts/fuzz_services.py) with a liveness check after each
  # category; the generator's needs models/panda like generator_node.test.
  add_rostest(test/launch/fuzz_evaluator.test DEPENDENCIES evaluator_node)
endif()

# ---- parts added per capability (each file: libraries, tools, benchmarks, tests) ------------
include(cmake/report.cmake)
include(cmake/dataset.cmake)
include(cmake/model.cmake)
include(cmake/generator.cmake)
include(cmake/pick.cmake)
include(cmake/pipeline.cmake)

# The strict config reader and the command-line number helper (both header-only, core/), and
# every shipped config (config/, models/) loading with its parser.
if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_config_parsing test/core/test_config_parsing.cpp)
  target_link_libraries(test_config_parsing yaml-cpp GTest::gtest_main)

  catkin_add_gtest(test_shipped_configs test/config/test_shipped_configs.cpp)
  target_link_libraries(test_shipped_configs graspldm_declutter graspldm_sim_physics
    graspldm_model_training graspldm_dataset_generator graspldm_object_library GTest::gtest_main)
  target_compile_definitions(test_shipped_configs PRIVATE GRASPLDM_REPO_DIR="${GRASPLDM_REPO_DIR}")

  # Every tool's --help and bad options, and the docs' ```bash quick-check blocks, run as a user would.
  catkin_add_gtest(test_tool_cli test/tools/test_tool_cli.cpp TIMEOUT 300)
  target_link_libraries(test_tool_cli GTest::gtest_main)
  target_compile_definitions(test_tool_cli PRIVATE GRASPLDM_REPO_DIR="${GRASPLDM_REPO_DIR}"
    GRASPLDM_TOOL_DIR="${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}")
  foreach(tool declutter evaluate_acronym evaluate_generator generate_dataset inspect_assets
      object_library_tool plot_csv sample_grasps train train_critic bench_dataset bench_generation
      bench_generator_service bench_grasp_trial bench_perception)
    if(TARGET ${tool})
      add_dependencies(test_tool_cli ${tool})
    endif()
  endforeach()
endif()
