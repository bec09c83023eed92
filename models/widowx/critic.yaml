# Local grasp critic of a GraspLDM model (graspldm_ros, grasp_critic.h).
points: 64
margin_x: 0.02
half_y: 0.03
behind_tcp: 0.07
beyond_tcp: 0.03
height_scale: 0.05
point_mlp: [64, 128, 256]
head_mlp: [256, 128]
gripper: widowx
tcp_depth: 0.093575
max_width: 0.056
collision_features: true
collision_margin: 0.003
gripper_boxes:
  - {finger: false, centre: [4.77395901e-18, -4.77395901e-18, 0.0215], rotation: [-0.5, -0.5, -0.5, 0.5], half: [0.0215, 0.0225, 0.018]}
  - {finger: false, centre: [1.2101431e-17, -1.2101431e-17, 0.0545], rotation: [-0.5, -0.5, -0.5, 0.5], half: [0.0115, 0.045, 0.008]}
  - {finger: true, centre: [0.038, -1.49880108e-17, 0.0675], rotation: [-0.5, -0.5, -0.5, 0.5], half: [0.012, 0.006, 0.0125]}
  - {finger: true, centre: [0.032, -2.07611706e-17, 0.0935], rotation: [-0.5, -0.5, -0.5, 0.5], half: [0.014, 0.004, 0.01]}
  - {finger: true, centre: [-0.038, -1.49880108e-17, 0.0675], rotation: [-0.5, -0.5, -0.5, 0.5], half: [0.012, 0.006, 0.0125]}
  - {finger: true, centre: [-0.032, -2.07611706e-17, 0.0935], rotation: [-0.5, -0.5, -0.5, 0.5], half: [0.014, 0.004, 0.01]}
training:
  batch: 128
  command: /work/runs/s4/wx/bin/train_critic --config config/tools/critic_widowx.yaml --data /work/datasets/widowx_v3 --model /work/models_out/widowx_v3 --steps 10000 --generated /work/eval/wx3_gen_train_s7/grasps.csv --generated /work/eval/wx3_gen_val_s7/grasps.csv --generated /work/eval/wx3_gen_train_s8fc/grasps.csv --generated /work/eval/wx3_gen_val_s8fc/grasps.csv
  dataset: /work/datasets/widowx_v3
  dataset_seed: objects 50000, sampling 1
  generated_files: /work/eval/wx3_gen_train_s7/grasps.csv, /work/eval/wx3_gen_val_s7/grasps.csv, /work/eval/wx3_gen_train_s8fc/grasps.csv, /work/eval/wx3_gen_val_s8fc/grasps.csv
  generated_fraction: 0.5
  generated_grasps: 102370 train, 14615 val
  manifest: /work/datasets/widowx_v3/manifest.json
  seed: 1
  steps: 10000
  steps_per_s: 29.73
  threads: 1
  val_accuracy: 0.8147
  val_generated_accuracy: 0.8011
  val_generated_top10: 0.9
  val_top10: 0.9077
