# dataset: the procedural object library, grasp dataset files, the antipodal sampler and the
# per-object dataset pipeline (docs/dataset.md).

# object library: 20 seeded families, train/val/test split by name, `objects:` YAML section.
add_library(graspldm_object_library
  src/data/object_library.cpp
  src/data/object_library_geometry.cpp)
target_link_libraries(graspldm_object_library graspldm_core yaml-cpp Qhull::qhull_r)

# object_library_tool --config FILE --out DIR [--family F] [--limit N]: OBJ files + CSV to look at.
add_executable(object_library_tool src/tools/object_library_tool.cpp)
target_link_libraries(object_library_tool graspldm_object_library)

# dataset io: per-object grasp + view files and the manifest (grasp_dataset.h).
add_library(graspldm_dataset_io src/data/grasp_dataset.cpp src/data/hdf5_compare.cpp)
target_link_libraries(graspldm_dataset_io graspldm_data ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES})

# grasp sampler: antipodal candidates + negatives, FCL-filtered (grasp_sampler.h).
add_library(graspldm_grasp_sampler src/data/grasp_sampler.cpp)
target_link_libraries(graspldm_grasp_sampler graspldm_collision graspldm_quality graspldm_core)

# dataset generator: per-object pipeline (sample → label → views → file), resume, stats. Its
# header is internal (src/data/dataset_generator.h): the tool, the benchmark and tests use it.
add_library(graspldm_dataset_generator
  src/data/dataset_generator.cpp
  src/data/dataset_generator_stats.cpp
  src/data/dataset_shards.cpp)
target_include_directories(graspldm_dataset_generator PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(graspldm_dataset_generator graspldm_grasp_sampler graspldm_dataset_io
  graspldm_object_library graspldm_evaluator graspldm_perception graspldm_sim_camera
  graspldm_sim_world graspldm_report yaml-cpp Threads::Threads)

# generate_dataset --config FILE --out DIR [--jobs N] [--limit N] [--object-root D]
#   [--acronym F --mesh-root D].
add_executable(generate_dataset src/tools/generate_dataset.cpp)
target_link_libraries(generate_dataset graspldm_dataset_generator graspldm_package_paths)

# merge_dataset --out DIR SHARD...: one dataset from the shards of generate_dataset --shard K/N;
# merge_dataset --compare A B: whether two dataset folders hold the same data (docs/cluster.md).
add_executable(merge_dataset src/tools/merge_dataset.cpp)
target_link_libraries(merge_dataset graspldm_dataset_generator)

graspldm_install(graspldm_object_library object_library_tool graspldm_dataset_io
  graspldm_grasp_sampler graspldm_dataset_generator generate_dataset merge_dataset)

if(GRASPLDM_BUILD_BENCHMARKS)
  # bench_dataset: objects/min and labelled grasps/s per stage, one core (printed table).
  add_executable(bench_dataset bench/bench_dataset.cpp)
  target_link_libraries(bench_dataset graspldm_dataset_generator graspldm_package_paths)
endif()

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_object_library test/data/test_object_library.cpp)
  target_link_libraries(test_object_library graspldm_object_library GTest::gtest_main)
  target_compile_definitions(test_object_library PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_grasp_sampler test/data/test_grasp_sampler.cpp)
  target_link_libraries(test_grasp_sampler graspldm_grasp_sampler graspldm_data GTest::gtest_main)
  target_compile_definitions(test_grasp_sampler PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_grasp_dataset test/data/test_grasp_dataset.cpp)
  target_link_libraries(test_grasp_dataset graspldm_dataset_io ${HDF5_CXX_LIBRARIES}
    ${HDF5_LIBRARIES} GTest::gtest_main)
  target_compile_definitions(test_grasp_dataset PRIVATE ${GRASPLDM_TEST_DEFINITIONS})

  catkin_add_gtest(test_dataset_generator test/data/test_dataset_generator.cpp
    test/data/test_dataset_meshes.cpp test/data/test_dataset_shards.cpp)
  add_dependencies(test_dataset_generator generate_dataset)
  # The meshes source's dataset is read back by the trainer's loader (model io; its quality
  # names live in graspldm_model).
  target_link_libraries(test_dataset_generator graspldm_dataset_generator graspldm_model
    GTest::gtest_main)
  target_compile_definitions(test_dataset_generator PRIVATE ${GRASPLDM_TEST_DEFINITIONS}
    GRASPLDM_PACKAGE_DIR="${GRASPLDM_REPO_DIR}"
    GRASPLDM_GENERATE_DATASET="$<TARGET_FILE:generate_dataset>")

  # A real single-node Slurm started by the test's script (skipped without slurm-wlm).
  catkin_add_gtest(test_slurm_cluster test/data/test_slurm_cluster.cpp)
  add_dependencies(test_slurm_cluster generate_dataset merge_dataset)
  target_link_libraries(test_slurm_cluster GTest::gtest_main)
  target_compile_definitions(test_slurm_cluster PRIVATE GRASPLDM_REPO_DIR="${GRASPLDM_REPO_DIR}")
endif()
