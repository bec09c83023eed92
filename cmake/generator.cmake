# generator targets (see CMakeLists.txt); tests inside if(CATKIN_ENABLE_TESTING).
#
# graspldm_generator_core   model-free steps (cloud checks, ranking, rounds, FCL scene filter),
#                           marker / planner geometry, evaluation metrics
# graspldm_generator        + the model call (needs graspldm_model)
# graspldm_generator_eval   report writer + evaluation loop (needs model, dataset, report)
# generator_node, evaluate_generator, bench_generator_service
#
# Everything that needs the model is guarded by if(TARGET graspldm_model) so that the rest
# builds and tests while the model library is being written. Tests that need a trained model
# (models/panda) skip with a message while that folder is absent.

set(GRASPLDM_MODEL_DIR "${GRASPLDM_REPO_DIR}/models/panda")

add_library(graspldm_generator_core
  src/generator/grasp_generation.cpp
  src/generator/grasp_geometry.cpp
  src/generator/generator_evaluation.cpp)
target_link_libraries(graspldm_generator_core graspldm_collision graspldm_core)

if(TARGET graspldm_report)
  add_library(graspldm_generator_report src/generator/generator_report.cpp)
  target_link_libraries(graspldm_generator_report graspldm_generator_core graspldm_report)
endif()

if(TARGET graspldm_model)
  add_library(graspldm_generator src/generator/grasp_generator.cpp)
  target_link_libraries(graspldm_generator graspldm_generator_core graspldm_model)

  add_executable(generator_node src/nodes/generator_node.cpp)
  add_dependencies(generator_node ${PROJECT_NAME}_generate_messages_cpp)
  target_link_libraries(generator_node graspldm_generator graspldm_ros_conversions
    ${catkin_LIBRARIES})

  # Service round trip against a running generator_node, and the in-process core call.
  add_executable(bench_generator_service bench/bench_generator_service.cpp)
  add_dependencies(bench_generator_service ${PROJECT_NAME}_generate_messages_cpp)
  target_compile_definitions(bench_generator_service PRIVATE
    GRASPLDM_MODEL_DIR="${GRASPLDM_MODEL_DIR}" ${GRASPLDM_TEST_DEFINITIONS})
  target_link_libraries(bench_generator_service graspldm_generator graspldm_ros_conversions
    graspldm_data ${catkin_LIBRARIES})

  if(TARGET graspldm_dataset_io AND TARGET graspldm_generator_report)
    add_library(graspldm_generator_eval src/generator/evaluation_runner.cpp)
    target_link_libraries(graspldm_generator_eval graspldm_generator graspldm_generator_report
      graspldm_dataset_io graspldm_evaluator graspldm_report)

    add_executable(evaluate_generator src/tools/evaluate_generator.cpp)
    target_compile_definitions(evaluate_generator PRIVATE
      GRASPLDM_URDF_DIR="${GRASPLDM_REPO_DIR}/urdf"
      GRASPLDM_DEFAULT_PROTOCOL="${GRASPLDM_REPO_DIR}/config/trial_protocol.yaml")
    target_link_libraries(evaluate_generator graspldm_generator_eval)
  endif()
endif()

set(GRASPLDM_GENERATOR_INSTALL graspldm_generator_core)
foreach(target graspldm_generator_report graspldm_generator graspldm_generator_eval generator_node
               evaluate_generator)
  if(TARGET ${target})
    list(APPEND GRASPLDM_GENERATOR_INSTALL ${target})
  endif()
endforeach()
install(TARGETS ${GRASPLDM_GENERATOR_INSTALL}
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  set(GRASPLDM_GENERATOR_TEST_SOURCES
    test/generator/test_grasp_generation.cpp
    test/generator/test_generator_evaluation.cpp)
  set(GRASPLDM_GENERATOR_TEST_LIBS graspldm_generator_core graspldm_data)
  if(TARGET graspldm_generator_report)
    list(APPEND GRASPLDM_GENERATOR_TEST_SOURCES test/generator/test_generator_report.cpp)
    list(APPEND GRASPLDM_GENERATOR_TEST_LIBS graspldm_generator_report)
  endif()
  if(TARGET graspldm_model_training)
    # Trains a tiny model in-process (seconds); the models/panda cases skip while it is absent.
    list(APPEND GRASPLDM_GENERATOR_TEST_SOURCES test/generator/test_grasp_generator_model.cpp)
    list(APPEND GRASPLDM_GENERATOR_TEST_LIBS graspldm_generator graspldm_model_training)
  endif()
  catkin_add_gtest(test_generator ${GRASPLDM_GENERATOR_TEST_SOURCES})
  target_link_libraries(test_generator ${GRASPLDM_GENERATOR_TEST_LIBS} GTest::gtest_main)
  target_compile_definitions(test_generator PRIVATE ${GRASPLDM_TEST_DEFINITIONS}
    GRASPLDM_MODEL_DIR="${GRASPLDM_MODEL_DIR}")

  if(TARGET graspldm_model)
    # Both rostests skip (GTEST_SKIP with the path) while models/panda is absent.
    add_rostest_gtest(test_generator_node test/launch/generator_node.test
      test/ros/test_generator_node.cpp)
    add_dependencies(test_generator_node ${PROJECT_NAME}_generate_messages_cpp generator_node)
    target_link_libraries(test_generator_node graspldm_ros_conversions ${catkin_LIBRARIES})

    add_rostest_gtest(test_pipeline_generate test/launch/pipeline_generate.test
      test/ros/test_pipeline_generate.cpp)
    add_dependencies(test_pipeline_generate ${PROJECT_NAME}_generate_messages_cpp generator_node
      sim_world_node perception_node evaluator_node)
    target_link_libraries(test_pipeline_generate graspldm_ros_conversions ${catkin_LIBRARIES})

    add_rostest(test/launch/fuzz_generator.test DEPENDENCIES generator_node)
  endif()
endif()
