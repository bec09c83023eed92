<?xml version="1.0"?>
<!--
  The simulated clutter world (Bullet) with its depth camera.

    roslaunch graspldm_ros sim_world.launch                          # packed, 5 objects, seed 0
    roslaunch graspldm_ros sim_world.launch scene_type:=pile seed:=3 depth_noise:=dex rviz:=true

  Publishes depth/image_raw + depth/camera_info (+ instance_mask) and tf world -> table,
  camera_depth_optical_frame, object_<id>; services /sim_world/reset_scene and
  /sim_world/remove_object. Every parameter with its default is in config/nodes/sim_world.yaml; the
  args below override the most used ones.
-->
<launch>
  <!-- ROS 1 has no authentication: loopback only unless ROS_IP / ROS_HOSTNAME say otherwise. -->
  <env name="ROS_IP" value="$(optenv ROS_IP 127.0.0.1)"/>
  <arg name="scene_type" default="packed" doc="packed | pile | single"/>
  <arg name="seed" default="0" doc="scene seed"/>
  <arg name="num_objects" default="5" doc="objects per scene, 1 .. 20"/>
  <arg name="depth_noise" default="none" doc="none | dex | lateral | blur | depth | stereo"/>
  <arg name="noise_seed" default="0"/>
  <arg name="rate" default="5.0" doc="camera frames per second"/>
  <arg name="rviz" default="false" doc="start rviz with config/rviz/sim_world.rviz"/>

  <node name="sim_world" pkg="graspldm_ros" type="sim_world_node" output="screen" required="true">
    <rosparam command="load" file="$(find graspldm_ros)/config/nodes/sim_world.yaml"/>
    <param name="scene_type" value="$(arg scene_type)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="num_objects" value="$(arg num_objects)"/>
    <param name="depth_noise" value="$(arg depth_noise)"/>
    <param name="noise_seed" value="$(arg noise_seed)"/>
    <param name="rate" value="$(arg rate)"/>
  </node>

  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz"
        args="-d $(find graspldm_ros)/config/rviz/sim_world.rviz -f world"/>
</launch>
