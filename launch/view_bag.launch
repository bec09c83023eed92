<?xml version="1.0"?>
<!--
  Replays a bag of the pipeline (record.launch, or test/data/packed_seed1.bag) into rviz with
  config/rviz/pipeline.rviz, on the bag's clock.

    roslaunch graspldm_ros view_bag.launch bag:=/tmp/run.bag
    roslaunch graspldm_ros view_bag.launch bag:=$(rospack find graspldm_ros)/test/data/packed_seed1.bag \
        perception:=true loop:=true

  perception:=true re-runs perception_node (config/nodes/perception.yaml) on the bag's depth images; the
  bag's own /perception_node/* topics are then replayed under /recorded/perception_node/* so the two never
  mix. /tf_static was recorded latched and is replayed latched by rosbag play (record.launch
  explains), so rviz and perception_node get the camera pose even though it is played once; with
  loop:=true it is played again at every loop, after tf2 has cleared its buffer on the jump back
  in time.
-->
<launch>
  <!-- ROS 1 has no authentication: loopback only unless ROS_IP / ROS_HOSTNAME say otherwise. -->
  <env name="ROS_IP" value="$(optenv ROS_IP 127.0.0.1)"/>
  <arg name="bag" doc="bag file to play"/>
  <arg name="rate" default="1.0" doc="playback speed factor"/>
  <arg name="loop" default="false"/>
  <arg name="perception" default="false" doc="re-run perception_node on the bag's depth"/>
  <arg name="rviz" default="true"/>

  <param name="use_sim_time" value="true"/>
  <arg name="loop_flag" value="$(eval '-l' if arg('loop') else '')"/>
  <arg name="remaps" value="$(eval ' '.join('/perception_node/%s:=/recorded/perception_node/%s' % (t, t) for t in
    ['scene_cloud', 'object_cloud', 'objects', 'object_markers']) if arg('perception') else '')"/>
  <!-- The delay lets rviz and perception_node subscribe before the first message. -->
  <node name="player" pkg="rosbag" type="play" output="screen"
        args="--clock -d 2 -r $(arg rate) $(arg loop_flag) $(arg bag) $(arg remaps)"/>

  <include if="$(arg perception)" file="$(find graspldm_ros)/launch/perception.launch"/>

  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find graspldm_ros)/config/rviz/pipeline.rviz"/>
</launch>
