# GraspLDM model (graspldm_ros): architecture, normalisation and provenance.
gripper: widowx
tcp_depth: 0.093575
min_width: 0.03
max_width: 0.074
position_scale: 0.1
rotation: 6d
mrp_scale: 0.5
encoder:
  num_points: 512
  min_points: 32
  sa1_centroids: 128
  sa1_neighbours: 16
  sa1_mlp: [64, 64, 128]
  sa2_centroids: 32
  sa2_neighbours: 16
  sa2_mlp: [128, 128, 256]
  global_mlp: [256, 512]
  shape_latent: 256
vae:
  hidden: 256
  encoder_blocks: 2
  decoder_blocks: 3
  latent: 16
diffusion:
  steps: 1000
  schedule: cosine
  beta_start: 5e-05
  beta_end: 0.001
  hidden: 256
  blocks: 3
  time_features: 64
  clip: 3
normalisation:
  quality_names: [object_in_gripper, epsilon, force_closure, volume, distance_to_center]
  quality_mean: [0, 0.0112558235, 0, 0.000558386339, 0.0234124915]
  quality_std: [1, 0.0104341036, 1, 0.000843279885, 0.0161956235]
training:
  batch: 8 objects x 64 grasps
  command: build_ws/devel/lib/graspldm_ros/train --config config/tools/train_widowx.yaml --data /work/datasets/widowx400 --out /work/models_out/widowx --vae-steps 2500 --ldm-steps 3000 --threads 1
  dataset: /work/datasets/widowx400
  dataset_seed: objects 50000, sampling 1
  ldm_steps: 3000
  ldm_steps_per_s: 16.54
  manifest: /work/datasets/widowx400/manifest.json
  seed: 1
  threads: 1
  train_config: config/tools/train_widowx.yaml
  vae_steps: 2500
  vae_steps_per_s: 3.362
  val_accuracy: 0.7594
  val_generation_precision: 0.6406
  val_vae_precision: 0.3047
