# Clutter-removal benchmark (eval::DeclutterConfig; `declutter` CLI, DESIGN.md §9). Every key is
# optional; the CLI's options override them. VGN / GIGA / IGD report 100 rounds x 5 seeds of
# 5 objects, single side view, dex noise.
method: baseline            # label in the records (the CLI sets it from --method / --label)
scenes: [packed, pile]
noises: [dex]               # none dex lateral blur depth stereo; table rows per noise
seeds: 5                    # seeds 0..4 (or a list); round r of seed s uses scene seed s*100000+r
rounds: 100                 # per seed
num_objects: 5
gripper: panda              # panda | widowx
urdf_dir: ""                # "" = the package's urdf/
rules:
  max_consecutive_failures: 2   # VGN: the round ends after 2 failed grasps in a row
  max_attempts: 0               # <= 0: 3 x objects placed
filter_collisions: true     # drop grasps whose approach path hits the observed clusters / table (FCL)
collision_point_radius: 0.002   # m, each observed point is a ball of this radius
# Grasp screening before execution (eval::DeclutterConfig; each 0 = off). Measured with
# models/panda, 3 seeds x 10 rounds, packed / pile GSR under dex and stereo noise:
#   none of the four                        85.0 / 71.5   stereo 72.4 / 57.0
#   + collision_fill_holes_radius 4         84.6 / 71.0   stereo 76.8 / 65.1
#   + collision_shadow_depth 0.04           85.7 / 73.0   stereo 82.4 / 65.3
#   + approach_push 0.01                    87.4 / 78.3   stereo 84.9 / 76.0
#   + min_pad_depth 0.008                   91.7 / 84.6   stereo 87.2 / 84.3
# Failures that passed the approach check were neighbours' hidden backs (shadow) and grasps
# placed high or rolled over low objects, which close over them (push, pad depth).
collision_fill_holes_radius: 4  # px: approach check against the depth with rims refilled from the nearer side
collision_shadow_depth: 0.04    # m behind each visible neighbour point (along the camera ray) counts as occupied
approach_push: 0.01             # m: execute the deepest free pose up to this far along the approach ...
approach_push_step: 0.005       # m ... in these steps back to the proposed pose
min_pad_depth: 0.008            # m: every box of both fingers dips this far below the target's top (top-down: the whole pad)
# Memory of the round's failed grasps (5 seeds x 20 rounds, dex / blur GSR, DR in brackets):
# without it packed 89.6 (92.4) / 84.4 (84.7), pile 80.7 (75.0) / 79.2 (73.4); skipping grasps
# within 2 cm / 30 deg of a failed one 90.5 (94.6) / 85.3 (88.4), 81.8 (78.4) / 78.8 (73.0); and
# trying objects with a failed grasp last 89.8 (94.8) / 85.5 (90.5), 80.8 (81.2) / 80.5 (79.0).
failed_grasp_radius: 0.02       # m between TCPs; 0 = no memory (the same grasp on an unmoved object fails the same way)
failed_grasp_angle_deg: 30      # deg between approach axes
failed_target_distance: 0.02    # m: an object this close to a failed TCP is tried after the others; 0 = off
# true: a pass with the pad test but without the shadow before the relaxed one. 5 seeds x 100
# rounds, GSR off -> on: packed dex 92.0 -> 92.2, blur 88.3 -> 89.4, depth 87.0 -> 88.3, stereo
# 90.0 -> 90.4; pile dex 84.6 -> 84.9, blur 79.5 -> 79.5, depth 80.1 -> 80.1, stereo 78.8 -> 78.7.
pass_without_shadow: true
target_selection: height        # height = highest cluster with a free grasp; confidence = best grasp over all
settle_timeout: 2.0         # s simulated after each attempt (VGN remove_and_wait)
correct_depth_scale: true   # estimate the depth gain (dex noise: ~ +-3 %) from the table plane and undo it
# Depth-image pre-filter before back-projection (perception/depth_filter.h; same names as
# perception_node's parameters). The same filter runs for every noise type (none and dex too).
median_kernel: 5            # 0 = off, 3 or 5: median of the valid depths (per-pixel noise, stray pixels)
median_min_noise: 0.002     # m: only when the estimated per-pixel noise is at least this (see below)
jump_edge_threshold: 0.02   # 0 = off: drop pixels whose (2r+1)^2 window spans > this fraction of their depth
jump_edge_radius: 1         # r: flying pixels between an object edge and the table behind it (blur, lateral, stereo)
# With the grasp screen, r = 2 (3 seeds x 10 rounds): packed GSR dex 88.7, blur 91.6, depth 88.5
# (every packed drop within 5 points), pile dex 82.0, blur 74.4, depth 74.0 (-7.6 / -8.0); r = 1:
# packed 90.7 / 78.0 / 82.6, pile 83.5 / 79.4 / 78.8. r = 2 cuts faces seen at < 20 deg, which
# piles have more of. Kept at 1 (the dex targets).
# Measured (declutter, 3 seeds x 10 rounds): the filter fixes depth / blur / lateral, but an
# always-on median cost dex pile GSR ~12 points (66.4 -> 53.9; the jump-edge test alone: 63.4),
# hence median_min_noise: dex / blur / stereo images estimate well under 1 mm of per-pixel noise,
# "depth" noise about 9 mm. Stereo is not helped (its missing rims are not flying pixels).
smooth_sigma: 0.0           # px, Gaussian over valid pixels after the above; 0 = off (did not help here)
baseline:                   # the geometric top-down baseline (eval::TopDownBaseline)
  grasp_depth: 0.025        # m: TCP below the top of the cluster
  min_tcp_height: 0.015     # m above the table (the Panda fingertips reach 9.5 mm past the TCP)
  width_margin: 0.01        # m of opening beyond the cluster's width
  num_angles: 12            # closing axes tried, 15 deg apart from the minor axis (narrowest first)
pick_config: pick_execution.yaml   # relative to this file; or an inline `pick:` map
out_dir: ""                 # "" = no files (the CLI's --out)
resume: true
