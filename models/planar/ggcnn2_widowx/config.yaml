network:
  architecture: ggcnn2
  bins: 3
  input_size: 160
  width: 16
  unet_levels: 4
maps:
  map: binary
  max_width_px: 64
training:
  loss: mse
  positional_loss: true
  epochs: 60
  batch_size: 8
  lr: 0.002
  images_per_epoch: 0
  val_images: 80
  val_split: val
  patience: 8
  max_minutes: 30
  threads: 1
  seed: 1
  augment: true
prediction:
  smooth_sigma: 2
  num_grasps: 5
  min_distance_px: 8
  jaw_fraction: 0.5
  reference_forward: false
  precision: f32
