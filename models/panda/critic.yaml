# Local grasp critic of a GraspLDM model (graspldm_ros, grasp_critic.h).
points: 64
margin_x: 0.02
half_y: 0.03
behind_tcp: 0.07
beyond_tcp: 0.03
height_scale: 0.05
point_mlp: [64, 128, 256]
head_mlp: [256, 128]
gripper: panda
tcp_depth: 0.1034
max_width: 0.08
collision_features: true
collision_margin: 0.003
gripper_boxes:
  - {finger: false, centre: [0, 0, 0.008], rotation: [0, 0, -0.707106781, 0.707106781], half: [0.031, 0.031, 0.008]}
  - {finger: false, centre: [0, 0, 0.041], rotation: [0, 0, -0.707106781, 0.707106781], half: [0.03, 0.102, 0.025]}
  - {finger: true, centre: [0.052, 1.15463195e-17, 0.0764], rotation: [0, 0, -0.707106781, 0.707106781], half: [0.011, 0.008, 0.018]}
  - {finger: true, centre: [0.0476, 1.05693232e-17, 0.10365], rotation: [0, 0, -0.707106781, 0.707106781], half: [0.00875, 0.0076, 0.00925]}
  - {finger: true, centre: [-0.052, -1.15463195e-17, 0.0764], rotation: [0, 0, -0.707106781, 0.707106781], half: [0.011, 0.008, 0.018]}
  - {finger: true, centre: [-0.0476, -1.05693232e-17, 0.10365], rotation: [0, 0, -0.707106781, 0.707106781], half: [0.00875, 0.0076, 0.00925]}
training:
  batch: 128
  command: ./build_ws/devel/lib/graspldm_ros/train_critic --config config/tools/critic_panda.yaml --data /work/datasets/panda1000_dsc --model /work/models_out/critic_dsc_col --steps 10000 --generated /work/eval/dsc_gen_train_s7/grasps.csv --generated /work/eval/dsc_gen_val_s7/grasps.csv --generated /work/eval/dsc_gen_train_s8fc/grasps.csv --generated /work/eval/dsc_gen_val_s8fc/grasps.csv
  dataset: /work/datasets/panda1000_dsc
  dataset_seed: objects 0, sampling 1
  generated_files: /work/eval/dsc_gen_train_s7/grasps.csv, /work/eval/dsc_gen_val_s7/grasps.csv, /work/eval/dsc_gen_train_s8fc/grasps.csv, /work/eval/dsc_gen_val_s8fc/grasps.csv
  generated_fraction: 0.5
  generated_grasps: 86360 train, 8785 val
  manifest: /work/datasets/panda1000_dsc/manifest.json
  seed: 1
  steps: 10000
  steps_per_s: 28.01
  threads: 1
  val_accuracy: 0.818
  val_generated_accuracy: 0.8056
  val_generated_top10: 0.9159
  val_top10: 0.9023
