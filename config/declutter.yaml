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
settle_timeout: 2.0         # s simulated after each attempt (VGN remove_and_wait)
correct_depth_scale: true   # estimate the depth gain (dex noise: ~ +-3 %) from the table plane and undo it
# Depth-image pre-filter before back-projection (perception/depth_filter.h; same names as
# perception_node's parameters). The same filter runs for every noise type (none and dex too).
median_kernel: 5            # 0 = off, 3 or 5: median of the valid depths (per-pixel noise, stray pixels)
median_min_noise: 0.002     # m: only when the estimated per-pixel noise is at least this (see below)
jump_edge_threshold: 0.02   # 0 = off: drop pixels whose (2r+1)^2 window spans > this fraction of their depth
jump_edge_radius: 1         # r: flying pixels between an object edge and the table behind it (blur, lateral, stereo)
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
