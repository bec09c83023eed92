# The default Panda grasp dataset (generate_dataset --config config/tools/dataset_panda.yaml --out DIR).
# Sections: objects (the procedural library, same keys as objects_panda.yaml), gripper, sampling,
# labelling, views. Layout of the output: include/graspldm_ros/data/grasp_dataset.h.
objects:
  gripper: panda
  min_graspable_width: 0.015
  max_graspable_width: 0.07
  max_extent: 0.20
  seed: 0
  val_fraction: 0.1         # split by a hash of the name
  test_fraction: 0.1
  counts:                   # 364 objects: 260 primitives + 104 household-like
    box: 25
    cylinder: 24
    sphere: 13
    capsule: 17
    cone: 17
    torus: 10               # thick rings (2.2-2.8 cm tubes); fewer: they are the slowest to
                            # sample (~120 surface samples per grasp, most meet the table)
    mug: 28
    bowl: 17
    bottle: 28
    superquadric: 26
    convex_blob: 26
    l_shape: 14
    t_shape: 15
    curved_tube: 16          # household-like families (object_library.h): banana, fruit
    flat_plate: 16           # knives, spatulas, scissors, lids (wider than the opening), tags
    handled: 16              # hammers, saucepans, drills: one surface, handle stitched in
    large_box: 12            # two sides wider than the opening; 30 % with none inside it
    wide_can: 12             # 1.25-1.75 openings across: held by the rim wall or not at all
    flat_bottle: 16          # mustard / detergent: rounded-rectangle body, neck, cap
    bumpy_blob: 16           # non-convex fruit and potatoes
# Name (panda, widowx) or {urdf: path relative to the package}.
gripper: panda
sampling:
  grasps_per_object: 1000   # labelled candidates per object
  negative_fraction: 0.1    # random near-surface poses (mostly failures)
  friction: 0.5             # μ of the antipodal test (cone half-angle atan 0.5 = 26.6°)
  sample_cone_angle: 0.25   # closing direction tilted up to 14° from the inward normal
  width_margin: 0.005       # far side ≤ 0.075 m (Panda opens 0.08)
  max_depth_offset: 0.008   # TCP ± 8 mm along the approach (pads are 18.5 mm long)
  max_colliding_fraction: 0.2   # colliding antipodal candidates kept as failures, ≤ 20 %
  max_attempts_per_grasp: 300   # surface samples per wanted grasp before giving up. Only the
                                # hard objects use it: a lying torus needs ~120 (most poses
                                # meet the table), a superquadric up to ~150; most objects < 30.
                                # Sampling runs at ~5-10k samples/s, so ≤ 30 s at 1000 grasps.
  refine_closing: true      # a pair failing the friction test is re-cast once along the bisector
                            # of its two normals (cones, rounded shapes: see grasp_sampler.h)
  seed: 1                   # per-object seeds come from this and the object's name
labelling:
  physics: true             # Bullet trial per collision-free grasp
  protocol: config/tools/trial_protocol.yaml
  with_table: true          # object resting on the table (z = 0 of its mesh frame)
views:
  count: 8                  # partial views per object
  radius: [0.45, 0.75]      # camera distance from the object, m
  polar_deg: [25, 70]       # from straight above
  noise:
    model: dex              # sim/depth_noise.h; "none" for perfect depth
    fraction: 0.5           # share of views with noise
  # Undo the dex gain from the table plane as perception does in sim_pick and declutter
  # (SegmentationParams::correct_depth_scale): without it half the views sit 1-2 cm off the
  # object along the camera's rays. false (the key absent) until 2026-12 (models/README.md).
  correct_depth_scale: true
