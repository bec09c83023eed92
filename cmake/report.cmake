# report targets (see CMakeLists.txt); tests inside if(CATKIN_ENABLE_TESTING).

# report: PNG plots (drawn by gnuplot at run time), CSV logs, progress lines. ROS-free.
add_library(graspldm_report
  src/report/plot.cpp
  src/report/csv.cpp
  src/report/progress.cpp)

# bench_plot: time per figure (run by hand).
add_executable(bench_plot bench/bench_plot.cpp)
target_link_libraries(bench_plot graspldm_report)

# plot_csv: plots columns of any CSV log as a PNG.
add_executable(plot_csv src/tools/plot_csv.cpp)
target_link_libraries(plot_csv graspldm_report graspldm_core)

install(TARGETS graspldm_report plot_csv
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # The test decodes the PNGs with OpenCV.
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
  catkin_add_gtest(test_report test/report/test_report.cpp)
  target_link_libraries(test_report graspldm_report opencv_imgcodecs opencv_imgproc opencv_core
    Threads::Threads GTest::gtest_main)
endif()
