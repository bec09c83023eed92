# Procedural object library for the Franka Panda hand (read by ObjectLibraryConfig::fromYamlFile;
# the dataset config repeats this section). Every object has a graspable width (the narrowest
# horizontal width of its convex hull, i.e. what a top-down grasp must span) inside
# [min_graspable_width, max_graspable_width] and no extent above max_extent.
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
  counts:                   # 240 objects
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
