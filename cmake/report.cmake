# report: PNG plots (drawn by gnuplot at run time), CSV logs, progress lines. ROS-free.
add_library(graspldm_report
  src/report/plot.cpp
  src/report/csv.cpp
  src/report/progress.cpp)

# plot_csv: plots columns of any CSV log as a PNG.
add_executable(plot_csv src/tools/plot_csv.cpp)
target_link_libraries(plot_csv graspldm_report graspldm_core)

if(GRASPLDM_BUILD_BENCHMARKS)
  # bench_plot: time per figure (run by hand).
  add_executable(bench_plot bench/bench_plot.cpp)
  target_link_libraries(bench_plot graspldm_report)
endif()

graspldm_install(graspldm_report plot_csv)

if(CATKIN_ENABLE_TESTING)
  # The test decodes the PNGs with OpenCV.
  catkin_add_gtest(test_report test/report/test_report.cpp)
  target_link_libraries(test_report graspldm_report opencv_imgcodecs opencv_imgproc opencv_core
    Threads::Threads GTest::gtest_main)
endif()
