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
max_width: 0.074
training:
  batch: 128
  command: build_ws/devel/lib/graspldm_ros/train_critic --config config/tools/critic_widowx.yaml --data /work/datasets/widowx400 --model /work/models_out/wx_critic --steps 6000 --generated /work/eval/wx_gen_train/grasps.csv --generated /work/eval/wx_gen_val/grasps.csv
  dataset: /work/datasets/widowx400
  dataset_seed: objects 50000, sampling 1
  generated_files: /work/eval/wx_gen_train/grasps.csv, /work/eval/wx_gen_val/grasps.csv
  generated_fraction: 0.5
  generated_grasps: 20600 train, 2000 val
  manifest: /work/datasets/widowx400/manifest.json
  seed: 1
  steps: 6000
  steps_per_s: 10.02
  threads: 1
  val_accuracy: 0.757
  val_generated_accuracy: 0.647
  val_generated_top10: 0.65
  val_top10: 0.815
