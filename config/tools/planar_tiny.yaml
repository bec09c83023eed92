# Tiny planar dataset for tests: 2 objects x 2 scenes, a dozen trials each. Same sections as
# planar_panda.yaml (see there for what each key means); the image pre-filter is loosened so
# that failures are labelled too.
objects:
  gripper: panda
  seed: 0
  val_fraction: 0.0
  test_fraction: 0.0
  counts:
    box: 1
    sphere: 1               # small and round: some grasps squeeze it out
gripper: panda
seed: 1
scenes:
  per_object: 2
  crop: 384
  image_size: 320
  noise: {model: dex, fraction: 0.5}
labels:
  stride: 8
  angles: 12
  max_trials: 40
  max_normal_angle_deg: 80
