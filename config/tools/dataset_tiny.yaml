# Tiny dataset for tests and the model's smoke training: a handful of Panda objects with few
# grasps and views, generated in well under a minute on one core. Same layout and sections as
# dataset_panda.yaml (see there for what each key means).
objects:
  gripper: panda
  min_graspable_width: 0.015
  max_graspable_width: 0.07
  max_extent: 0.20
  seed: 0
  val_fraction: 0.25
  test_fraction: 0.25
  counts:                 # 5 objects; convex ones and a mug (HACD decomposition, handle, cavity)
    box: 2
    cylinder: 1
    sphere: 1
    mug: 1
gripper: panda
sampling:
  grasps_per_object: 32
  negative_fraction: 0.1
  friction: 0.5
  seed: 7
labelling:
  physics: true
  protocol: config/tools/trial_protocol.yaml
  with_table: true
views:
  count: 2
  radius: [0.45, 0.75]
  polar_deg: [25, 70]
  noise:
    model: dex
    fraction: 0.5
