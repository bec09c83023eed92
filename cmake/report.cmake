# report: PNG plots (OpenCV drawing + PNG codec), CSV logs, progress lines. ROS-free.
add_library(graspldm_report
  src/report/plot.cpp
  src/report/csv.cpp
  src/report/progress.cpp)
target_link_libraries(graspldm_report opencv_core opencv_imgproc opencv_imgcodecs)

# plot_csv: plots columns of any CSV log as a PNG.
add_executable(plot_csv src/tools/plot_csv.cpp)
target_link_libraries(plot_csv graspldm_report)

graspldm_install(graspldm_report plot_csv)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_report test/report/test_report.cpp)
  target_link_libraries(test_report graspldm_report opencv_imgcodecs opencv_imgproc opencv_core
    Threads::Threads GTest::gtest_main)
endif()
