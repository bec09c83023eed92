<?xml version="1.0"?>
<package format="2">
  <name>graspldm_ros</name>
  <version>0.1.0</version>
  <description>
    6-DoF grasp generation from depth images with a latent diffusion model (GraspLDM-style),
    checked in physics (Bullet) and with analytic quality metrics, for ROS 1.
  </description>
  <maintainer email="graspldm-ros@example.org">graspldm_ros developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>roscpp</depend>
  <depend>roslib</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>image_transport</depend>
  <depend>cv_bridge</depend>
  <depend>message_filters</depend>
  <depend>eigen</depend>
  <depend>urdfdom</depend>
  <depend>assimp</depend>
  <depend>hdf5</depend>
  <depend>libopencv-dev</depend>
  <depend>benchmark</depend>
  <depend>libqhull</depend>
  <depend>fcl</depend>
  <depend>octomap</depend>
  <depend>bullet</depend>
  <depend>yaml-cpp</depend>
  <depend>libpcl-all-dev</depend>
  <depend>nlohmann-json-dev</depend>
  <build_depend>libcli11-dev</build_depend>
  <depend>libtorch-dev</depend>

  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz</exec_depend>
  <!-- report figures: the PNG plots are drawn by gnuplot (pngcairo) -->
  <exec_depend>gnuplot-nox</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <!-- perception: bags (record / view / regression test), headless rviz test -->
  <exec_depend>rosbag</exec_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>rosgraph</test_depend>
  <test_depend>xvfb</test_depend>
  <test_depend>imagemagick</test_depend>
</package>
