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
training:
  batch: 128
  command: build_ws/devel/lib/graspldm_ros/train_critic --config config/critic_panda.yaml --data /work/datasets/panda1000 --model /work/models_out/critic_v3 --steps 10000 --generated /work/eval/gen_train_v1/grasps.csv --generated /work/eval/gen_val_v1/grasps.csv --generated /work/eval/gen_train_v2/grasps.csv --generated /work/eval/gen_val_v2/grasps.csv
  dataset: /work/datasets/panda1000
  dataset_seed: objects 0, sampling 1
  generated_files: /work/eval/gen_train_v1/grasps.csv, /work/eval/gen_val_v1/grasps.csv, /work/eval/gen_train_v2/grasps.csv, /work/eval/gen_val_v2/grasps.csv
  generated_fraction: 0.5
  generated_grasps: 87600 train, 8800 val
  manifest: /work/datasets/panda1000/manifest.json
  seed: 1
  steps: 10000
  steps_per_s: 24.8
  threads: 1
  val_accuracy: 0.7598
  val_generated_accuracy: 0.661
  val_generated_top10: 0.7136
  val_top10: 0.8318
