# GraspLDM model (graspldm_ros): architecture, normalisation and provenance.
gripper: widowx
tcp_depth: 0.093575
min_width: 0.012
max_width: 0.056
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
  quality_mean: [0, 0.0117927103, 0, 0.000611474747, 0.020353947]
  quality_std: [1, 0.013107426, 1, 0.0009640602, 0.0149363734]
training:
  batch: 8 objects x 64 grasps
  command: /work/runs/s4/wx/bin/train --config config/tools/train_widowx.yaml --data /work/datasets/widowx_v3 --out /work/models_out/widowx_v3 --vae-steps 6000 --ldm-steps 12000 --threads 1 --resume
  dataset: /work/datasets/widowx_v3
  dataset_seed: objects 50000, sampling 1
  ldm_steps: 12000
  ldm_steps_per_s: 17.38
  manifest: /work/datasets/widowx_v3/manifest.json
  seed: 1
  threads: 1
  train_config: config/tools/train_widowx.yaml
  vae_steps: 6000
  vae_steps_per_s: 12.54
  val_accuracy: 0.8087
  val_generation_precision: 0.9688
  val_vae_precision: 0.8477
