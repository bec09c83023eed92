# GraspLDM model (graspldm_ros): architecture, normalisation and provenance.
gripper: panda
tcp_depth: 0.1034
min_width: 0
max_width: 0.08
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
  quality_mean: [0, 0.0125498678, 0, 0.000691615886, 0.0235697536]
  quality_std: [1, 0.0131655641, 1, 0.00101976995, 0.0204918631]
training:
  batch: 8 objects x 64 grasps
  command: ./build_ws/devel/lib/graspldm_ros/train --config config/tools/train_panda.yaml --data /work/datasets/panda1000_dsc --out /work/models_out/panda_dsc --vae-steps 6000 --ldm-steps 12000 --threads 1
  dataset: /work/datasets/panda1000_dsc
  dataset_seed: objects 0, sampling 1
  ldm_steps: 12000
  ldm_steps_per_s: 16.63
  manifest: /work/datasets/panda1000_dsc/manifest.json
  seed: 1
  threads: 1
  train_config: config/tools/train_panda.yaml
  vae_steps: 6000
  vae_steps_per_s: 10.95
  val_accuracy: 0.7823
  val_generation_precision: 0.9629
  val_vae_precision: 0.6152
