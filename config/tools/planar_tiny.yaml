# Tiny planar dataset for tests: 2 objects x 2 scenes, few trials. Same sections as
# planar_panda.yaml (see there for what each key means).
objects:
  gripper: panda
  seed: 0
  val_fraction: 0.0
  test_fraction: 0.0
  counts:
    box: 1
    cylinder: 1
gripper: panda
seed: 1
scenes:
  per_object: 2
  crop: 384
  image_size: 320
  noise: {model: dex, fraction: 0.5}
labels:
  stride: 12
  angles: 6
  max_trials: 12
