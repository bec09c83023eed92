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
  command: ./build_ws/devel/lib/graspldm_ros/train_critic --config config/critic_panda.yaml --data /work/datasets/panda1000_dsc --model /work/models_out/critic_dsc --steps 10000 --generated /work/eval/dsc_gen_train_s7/grasps.csv --generated /work/eval/dsc_gen_val_s7/grasps.csv --generated /work/eval/dsc_gen_train_s8fc/grasps.csv --generated /work/eval/dsc_gen_val_s8fc/grasps.csv
  dataset: /work/datasets/panda1000_dsc
  dataset_seed: objects 0, sampling 1
  generated_files: /work/eval/dsc_gen_train_s7/grasps.csv, /work/eval/dsc_gen_val_s7/grasps.csv, /work/eval/dsc_gen_train_s8fc/grasps.csv, /work/eval/dsc_gen_val_s8fc/grasps.csv
  generated_fraction: 0.5
  generated_grasps: 86360 train, 8785 val
  manifest: /work/datasets/panda1000_dsc/manifest.json
  seed: 1
  steps: 10000
  steps_per_s: 28.33
  threads: 1
  val_accuracy: 0.8102
  val_generated_accuracy: 0.7929
  val_generated_top10: 0.9091
  val_top10: 0.8818
