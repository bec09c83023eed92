<?xml version="1.0"?>
<!--
  generator_node with the shipped model: service /generator/generate_grasps, topics
  /generator/grasps and /generator/grasp_markers. Object requests (object_id) and the collision
  filter use /perception_node/objects and /perception_node/scene_cloud.

    roslaunch graspldm_ros generator.launch                        # models/panda, 1 thread
    roslaunch graspldm_ros generator.launch model:=/path/to/model threads:=2

  Every parameter with its default is in config/nodes/generator.yaml.
-->
<launch>
  <!-- ROS 1 has no authentication: loopback only unless ROS_IP / ROS_HOSTNAME say otherwise. -->
  <env name="ROS_IP" value="$(optenv ROS_IP 127.0.0.1)"/>
  <arg name="model" default="$(find graspldm_ros)/models/panda" doc="model directory"/>
  <arg name="threads" default="1"/>
  <arg name="gripper" default="" doc="'' = the model's gripper; panda | widowx"/>

  <node name="generator" pkg="graspldm_ros" type="generator_node" output="screen" required="true">
    <rosparam command="load" file="$(find graspldm_ros)/config/nodes/generator.yaml"/>
    <param name="model" value="$(arg model)"/>
    <param name="threads" value="$(arg threads)"/>
    <param if="$(eval arg('gripper') != '')" name="gripper" value="$(arg gripper)"/>
  </node>
</launch>
