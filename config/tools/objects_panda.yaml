# Procedural object library for the Franka Panda hand (read by ObjectLibraryConfig::fromYamlFile;
# the dataset config repeats this section). Every object has a graspable width (the narrowest
# horizontal width of its convex hull, i.e. what a top-down grasp must span) inside
# [min_graspable_width, max_graspable_width] and no extent above max_extent.
# Family sizes (src/data/object_library.cpp, reasons there) are chosen so that every object has
# at least 1000 labelled grasps with >= 25 % successes in the Bullet trial on the table
# (dataset_panda.yaml): rings, cones, lying capsules, blobs and superquadrics tall enough for the
# pads to reach their widest part above the table; round objects at most 6 cm across; cones
# tapered at most 11 degrees; blobs centrally symmetric (parallel opposite facets) with at most
# 48 hull vertices; L / T profiles 1.5-2.8 cm deep with 1.5-3 cm arms.
objects:
  gripper: panda
  # Opening 0–0.08 m: 1 cm of room left at the top so the fingers clear the object on approach;
  # below 1.5 cm the pads (17.5 mm wide) barely overlap the object.
  min_graspable_width: 0.015
  max_graspable_width: 0.07
  max_extent: 0.20          # m, largest dimension (ACRONYM objects are mostly 5–20 cm)
  seed: 0                   # object k of a family gets seed + k, named <family>_<seed %05d>
  val_fraction: 0.1         # split by a hash of the name: adding objects never moves one
  test_fraction: 0.1
  counts:                   # 344 objects: 240 primitives, 104 household-like
    box: 24
    cylinder: 24
    sphere: 12
    capsule: 16
    cone: 16
    torus: 12
    mug: 24
    bowl: 16
    bottle: 24
    superquadric: 24
    convex_blob: 24
    l_shape: 12
    t_shape: 12
    curved_tube: 16          # household-like families (object_library.h): banana, fruit
    flat_plate: 16           # knives, spatulas, scissors, lids (wider than the opening), tags
    handled: 16              # hammers, saucepans, drills: one surface, handle stitched in
    large_box: 12            # two sides wider than the opening; 30 % with none inside it
    wide_can: 12             # 1.25-1.75 openings across: held by the rim wall or not at all
    flat_bottle: 16          # mustard / detergent: rounded-rectangle body, neck, cap
    bumpy_blob: 16           # non-convex fruit and potatoes
