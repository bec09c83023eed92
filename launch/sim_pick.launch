<?xml version="1.0"?>
<!--
  The simulated pick pipeline (docs/pick_pipeline.md): sim_world_node (Bullet clutter scene + depth
  camera) → perception_node (objects) → generator_node (GraspLDM grasps) → pick_executor_node,
  which runs rounds of reset_scene / generate_grasps / execute_grasp (a free-floating gripper in
  the same Bullet world) and prints one status line per event and finally
    pick pipeline done: 1 round(s), 4/5 objects picked in 5 attempt(s): GSR 80.0 %, DR 80.0 %

    roslaunch graspldm_ros sim_pick.launch                                # panda, packed, 1 round
    roslaunch graspldm_ros sim_pick.launch scene_type:=pile rounds:=10 depth_noise:=dex rviz:=true
    roslaunch graspldm_ros sim_pick.launch gripper:=widowx                # models/widowx
    roslaunch graspldm_ros sim_pick.launch rounds:=5 bag:=/tmp/pick.bag   # + rosbag record
    roslaunch graspldm_ros sim_pick.launch method:=planar                 # models/planar/ggcnn2_panda
    roslaunch graspldm_ros sim_pick.launch method:=planar gripper:=widowx # models/planar/ggcnn2_widowx

  method:=planar runs planar_grasp_node (a planar network, or model:=geometric) in place of
  generator_node, and the world's camera looks straight down from 0.5 m above the workspace
  centre (the planar dataset's view, the benchmark's top camera); the executor calls its
  ~detect_grasps once per image and gives each cluster the grasps whose TCP lies on it.

  The executor is required and (shutdown_when_done) exits after the last round, so roslaunch
  ends with it. evaluator_node (~evaluate_grasps on world objects) runs alongside for manual
  checks. Parameters: config/nodes/sim_world.yaml, perception.yaml, generator.yaml, pick_executor.yaml.
-->
<launch>
  <!-- ROS 1 has no authentication: loopback only unless ROS_IP / ROS_HOSTNAME say otherwise. -->
  <env name="ROS_IP" value="$(optenv ROS_IP 127.0.0.1)"/>
  <arg name="gripper" default="panda" doc="panda | widowx"/>
  <arg name="method" default="ldm" doc="ldm (generator_node) | planar (planar_grasp_node, top camera)"/>
  <arg name="model" doc="model directory (planar: a train_planar folder or geometric)"
       default="$(eval find('graspldm_ros') + ('/models/' + arg('gripper') if arg('method') != 'planar' else '/models/planar/ggcnn2_' + arg('gripper')))"/>
  <arg name="scene_type" default="packed" doc="packed | pile | single"/>
  <arg name="seed" default="0" doc="scene seed of round 0; round r uses seed + r"/>
  <arg name="num_objects" default="5" doc="objects per scene"/>
  <!-- The WidowX (its pads open 1.2-5.6 cm) gets the built-in primitives resized for it: three of
       them are 6-7 cm across, wider than its open pads (config/tools/object_sets/widowx_primitives.yaml). -->
  <arg name="object_set" default="$(eval find('graspldm_ros') + '/config/tools/object_sets/widowx_primitives.yaml' if arg('gripper') == 'widowx' else '')"
       doc="object set file (docs/simulation.md); '' = built-in primitives (gripper:=widowx: widowx_primitives.yaml)"/>
  <arg name="object_root" default="" doc="the set's relative paths resolve against this; '' = its folder"/>
  <arg name="rounds" default="1"/>
  <arg name="max_attempts" default="0" doc="grasps per round at most; 0 = 3 x objects placed"/>
  <arg name="depth_noise" default="none" doc="none | dex | lateral | blur | depth | stereo"/>
  <arg name="rate" default="5.0" doc="camera frames per second"/>
  <arg name="threads" default="1" doc="generator threads"/>
  <arg name="results_file" default="" doc="CSV of every attempt; '' = none"/>
  <arg name="evaluator" default="true" doc="also start evaluator_node"/>
  <arg name="shutdown_when_done" default="true" doc="exit (and end roslaunch) after the rounds"/>
  <arg name="rviz" default="false" doc="start rviz with config/rviz/pipeline.rviz"/>
  <arg name="screen" default="true" doc="screen the generator's grasps before executing (clutter::GraspScreen)"/>
  <arg name="correct_depth_scale" default="true" doc="perception undoes a depth gain (dex noise) from the table plane"/>
  <arg name="bag" default="" doc="record the run into this bag (launch/record.launch); '' = no"/>

  <node name="sim_world" pkg="graspldm_ros" type="sim_world_node" output="screen" required="true">
    <rosparam command="load" file="$(find graspldm_ros)/config/nodes/sim_world.yaml"/>
    <param name="scene_type" value="$(arg scene_type)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="num_objects" value="$(arg num_objects)"/>
    <param name="object_set" value="$(arg object_set)"/>
    <param name="object_root" value="$(arg object_root)"/>
    <param name="depth_noise" value="$(arg depth_noise)"/>
    <param name="rate" value="$(arg rate)"/>
    <!-- Planar: straight down from 0.5 m above the workspace centre, image x along world +x. -->
    <param if="$(eval arg('method') == 'planar')" name="camera/polar" value="0.0"/>
    <param if="$(eval arg('method') == 'planar')" name="camera/radius" value="0.5"/>
    <rosparam if="$(eval arg('method') == 'planar')" param="camera/target">[0.15, 0.15, 0.0]</rosparam>
  </node>

  <node name="perception_node" pkg="graspldm_ros" type="perception_node" output="screen"
        required="true">
    <rosparam command="load" file="$(find graspldm_ros)/config/nodes/perception.yaml"/>
    <param name="target_frame" value="world"/>
    <!-- The declutter benchmark's perception (config/tools/declutter.yaml): the simulated sensor's
         depth gain undone from the known table, the gated median, the flying-pixel test, and
         the hole-filled obstacle cloud for pick_executor's grasp screen. -->
    <param name="correct_depth_scale" value="$(arg correct_depth_scale)"/>
    <param name="median_kernel" value="5"/>
    <param name="median_min_noise" value="0.002"/>
    <param name="jump_edge_threshold" value="0.02"/>
    <param name="jump_edge_radius" value="1"/>
    <param name="obstacle_fill_holes_radius" value="4"/>
  </node>

  <!-- Named generator_node: config/rviz/pipeline.rviz and record.launch use /generator_node/*. Not
       required: without a model it exits at start-up and the executor reports that. -->
  <node if="$(eval arg('method') != 'planar')" name="generator_node" pkg="graspldm_ros"
        type="generator_node" output="screen">
    <rosparam command="load" file="$(find graspldm_ros)/config/nodes/generator.yaml"/>
    <param name="model" value="$(arg model)"/>
    <param name="threads" value="$(arg threads)"/>
    <param name="gripper" value="$(arg gripper)"/>
  </node>

  <include if="$(eval arg('method') == 'planar')" file="$(find graspldm_ros)/launch/planar.launch">
    <arg name="model" value="$(arg model)"/>
    <arg name="gripper" value="$(arg gripper)"/>
    <!-- The executor screens them: many candidates, as the benchmark's planar method. -->
    <arg name="candidates" value="$(eval 'peaks' if arg('model') == 'geometric' else 'dense')"/>
  </include>

  <node if="$(arg evaluator)" name="evaluator" pkg="graspldm_ros" type="evaluator_node"
        output="screen"/>

  <node name="pick_executor" pkg="graspldm_ros" type="pick_executor_node" output="screen"
        required="true">
    <rosparam command="load" file="$(find graspldm_ros)/config/nodes/pick_executor.yaml"/>
    <param name="gripper" value="$(arg gripper)"/>
    <param name="rounds" value="$(arg rounds)"/>
    <param name="scene_type" value="$(arg scene_type)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="num_objects" value="$(arg num_objects)"/>
    <param name="max_attempts" value="$(arg max_attempts)"/>
    <param name="results_file" value="$(arg results_file)"/>
    <param name="shutdown_when_done" value="$(arg shutdown_when_done)"/>
    <param name="screen" value="$(arg screen)"/>
    <param name="grasp_source" value="$(eval 'detect_planar_grasps' if arg('method') == 'planar' else 'generate_grasps')"/>
    <remap from="objects" to="/perception_node/objects"/>
    <remap from="obstacle_cloud" to="/perception_node/obstacle_cloud"/>
    <remap from="reset_scene" to="/sim_world/reset_scene"/>
    <remap from="execute_grasp" to="/sim_world/execute_grasp"/>
    <remap from="generate_grasps" to="/generator_node/generate_grasps"/>
    <remap from="detect_planar_grasps" to="/planar_grasps/detect_grasps"/>
  </node>

  <include if="$(eval arg('bag') != '')" file="$(find graspldm_ros)/launch/record.launch">
    <arg name="output" value="$(arg bag)"/>
    <arg name="extra_topics" value="/pick_executor/status /pick_executor/executed_grasp"/>
  </include>

  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz"
        args="-d $(find graspldm_ros)/config/rviz/pipeline.rviz -f world"/>
</launch>
