# pick_executor_node parameters (src/nodes/pick_executor_node.cpp); launch/sim_pick.launch loads
# this file, then sets gripper, rounds, scene_type, seed, num_objects, max_attempts and
# shutdown_when_done from its args. Round-end rules as VGN / GIGA (docs/pick_pipeline.md).
reset_scene: true             # reset the world's scene at the start of every round (seed + round)
max_attempts: 0               # grasps per round at most; 0 = 3 x objects placed (as config/tools/declutter.yaml)
max_consecutive_failures: 2   # VGN / GIGA: two failed grasps in a row end the round
num_grasps: 200               # generator candidates per target object (clutter::kPickNumGrasps: the best 200 of 2 rounds)
sampling_steps: 0             # DDIM steps; 0 = the generator's default (config/nodes/generator.yaml)
sampling_rounds: 0            # best num_grasps of this many rounds; 0 = the generator's default (2; 9 = IGD's N = 9)
confidence_threshold: 0.0     # drop candidates below this confidence
filter_collisions: true       # the generator drops grasps colliding with the scene cloud
seed_grasps: 0                # sampling seed of the first request (+1 per request)
grasp_source: generate_grasps # or detect_planar_grasps (planar_grasp_node, sim_pick.launch method:=planar)
planar_num_grasps: 100        # planar: grasps asked per image (the planar node's ~max_grasps caps them)
planar_target_radius: 0.01    # m, planar: a grasp goes to the cluster its TCP is this close to
settle_time: 0.5              # s after a reset / pick before a depth image counts as current
perception_timeout: 10.0      # s waiting for such an image's objects
service_timeout: 120.0        # s waiting for the services at start-up (the model loads first)
results_file: ""              # CSV of every attempt, appended; "" = none
# Target order, screening of the generator's grasps and failure memory: clutter::PickPlanner, the
# planner the declutter benchmark runs, with its keys and defaults from config/tools/pick_planner.yaml
# (planner_config: "" = that file). A key of that file set here or as a `~` parameter overrides
# it (sim_pick.launch sets screen).
planner_config: ""
camera_frame: camera_depth_optical_frame   # the shadow's viewpoint (tf); without it no shadow
table_height: 0.0             # m, world z of the table top
pre_grasp_distance: 0.05      # m, approach path checked (sim_world executes from 5 cm back)
