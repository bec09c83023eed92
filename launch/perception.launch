<?xml version="1.0"?>
<!--
  perception_node with config/nodes/perception.yaml: depth image + CameraInfo -> objects in target_frame.

    roslaunch graspldm_ros perception.launch                                # on sim_world.launch
    roslaunch graspldm_ros perception.launch depth:=/camera/depth/image_rect_raw \
        camera_info:=/camera/depth/camera_info                              # a real RGB-D camera

  Publishes /<name>/scene_cloud, /<name>/objects (graspldm_ros/DetectedObjects) and
  /<name>/object_markers.
-->
<launch>
  <!-- ROS 1 has no authentication: loopback only unless ROS_IP / ROS_HOSTNAME say otherwise. -->
  <env name="ROS_IP" value="$(optenv ROS_IP 127.0.0.1)"/>
  <arg name="name" default="perception_node" doc="node name (its outputs live under /name)"/>
  <arg name="depth" default="/depth/image_raw" doc="depth image topic (32FC1 m or 16UC1 mm)"/>
  <arg name="camera_info" default="/depth/camera_info" doc="its CameraInfo topic"/>
  <arg name="target_frame" default="world"/>
  <arg name="required" default="false"/>

  <node name="$(arg name)" pkg="graspldm_ros" type="perception_node" output="screen" required="$(arg required)">
    <rosparam command="load" file="$(find graspldm_ros)/config/nodes/perception.yaml"/>
    <param name="target_frame" value="$(arg target_frame)"/>
    <remap from="depth/image_raw" to="$(arg depth)"/>
    <remap from="depth/camera_info" to="$(arg camera_info)"/>
  </node>
</launch>
