# pick_executor_node parameters (src/nodes/pick_executor_node.cpp); launch/sim_pick.launch loads
# this file, then sets gripper, rounds, scene_type, seed, num_objects, max_attempts and
# shutdown_when_done from its args. Round-end rules as VGN / GIGA (DESIGN.md §9).
reset_scene: true             # reset the world's scene at the start of every round (seed + round)
max_attempts: 0               # grasps per round at most; 0 = objects placed + 2
max_consecutive_failures: 2   # VGN / GIGA: two failed grasps in a row end the round
num_grasps: 100               # generator candidates per target object
sampling_steps: 0             # DDIM steps; 0 = the generator's default (config/nodes/generator.yaml)
sampling_rounds: 1            # 9 = IGD's N = 9
confidence_threshold: 0.0     # drop candidates below this confidence
filter_collisions: true       # the generator drops grasps colliding with the scene cloud
seed_grasps: 0                # sampling seed of the first request (+1 per request)
settle_time: 0.5              # s after a reset / pick before a depth image counts as current
perception_timeout: 10.0      # s waiting for such an image's objects
service_timeout: 120.0        # s waiting for the services at start-up (the model loads first)
results_file: ""              # CSV of every attempt, appended; "" = none
# Screening of the generator's grasps before one is executed (eval::GraspScreen, the same checks
# as the declutter benchmark and config/tools/declutter.yaml's values): approach path against every
# detected object and the table, the occlusion shadow of the other objects, the deepest free pose
# up to approach_push along the approach, and every finger box min_pad_depth below the target's
# top; when no object has a grasp that passes, a pass without the shadow, then one without shadow and pad test.
screen: true                  # false: execute the generator's first grasp as it is
best_over_objects: false      # false: highest object first; true: best passing grasp of all objects
camera_frame: camera_depth_optical_frame   # the shadow's viewpoint (tf); without it no shadow
table_height: 0.0             # m, world z of the table top
collision_point_radius: 0.002 # m, each observed point is a ball of this radius
pre_grasp_distance: 0.05      # m, approach path checked (sim_world executes from 5 cm back)
shadow_depth: 0.04            # m behind each visible point of the other objects; 0 = off
approach_push: 0.01           # m; 0 = the grasp as generated
approach_push_step: 0.005     # m
min_pad_depth: 0.008          # m; 0 = off
failed_grasp_radius: 0.02     # m: grasps within this (TCP) and 30 deg of one that failed this round are skipped; 0 = off
failed_grasp_angle_deg: 30    # deg between approach axes
failed_target_distance: 0.02  # m: objects this close to a failed grasp's TCP are tried after the others; 0 = off
pass_without_shadow: true    # a pass with the pad test but no shadow before the relaxed one; false = strict, then relaxed
