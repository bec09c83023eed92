<?xml version="1.0"?>
<!--
  Records the pipeline into a bag: the camera (depth, camera_info, instance mask), /tf and
  /tf_static, perception's clouds and objects, and the generator's grasps.

    roslaunch graspldm_ros record.launch output:=/tmp/run.bag duration:=10
    roslaunch graspldm_ros view_bag.launch bag:=/tmp/run.bag

  /tf_static: rosbag record keeps each connection's header, and a tf2 static broadcaster's
  connection is latched (latching=1), so rosbag play re-advertises /tf_static latched: nodes that
  subscribe after its one message was played still receive it. Start this launch after the
  static broadcasters (sim_world_node, robot_state_publisher) exist or at the same time; record
  subscribes and gets the latched message either way. Do not start playback with -s past the
  message's time (the one message would be skipped).
-->
<launch>
  <!-- ROS 1 has no authentication: loopback only unless ROS_IP / ROS_HOSTNAME say otherwise. -->
  <env name="ROS_IP" value="$(optenv ROS_IP 127.0.0.1)"/>
  <arg name="output" default="$(env HOME)/graspldm_pipeline.bag" doc="bag file to write"/>
  <arg name="duration" default="0" doc="seconds to record; 0 = until stopped"/>
  <arg name="compression" default="lz4" doc="lz4 | bz2 | none"/>
  <arg name="with_mask" default="true" doc="also record /instance_mask (simulated world only)"/>
  <arg name="extra_topics" default="" doc="more topics, space separated"/>

  <arg name="mask_topic" value="$(eval '/instance_mask' if arg('with_mask') else '')"/>
  <arg name="topics" value="/depth/image_raw /depth/camera_info /tf /tf_static
    /perception_node/scene_cloud /perception_node/object_cloud /perception_node/objects /perception_node/object_markers
    /generator_node/grasps /generator_node/grasp_markers /sim_world/object_markers
    $(arg mask_topic) $(arg extra_topics)"/>
  <arg name="compress" value="$(eval {'lz4': '--lz4', 'bz2': '--bz2', 'none': ''}[arg('compression')])"/>
  <arg name="limit" value="$(eval '--duration=%s' % arg('duration') if float(arg('duration')) > 0 else '')"/>

  <node name="record" pkg="rosbag" type="record" output="screen" required="true"
        args="$(arg compress) $(arg limit) -O $(arg output) $(arg topics)"/>
</launch>
