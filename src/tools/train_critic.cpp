// train_critic --config config/tools/critic_panda.yaml --data DATASET_DIR --model MODEL_DIR
// [--resume]
//              [--steps N] [--jobs N] [--generated GRASPS.csv ...] [--urdf-dir DIR]  (--help lists
//              them)
//
// Trains the local grasp critic (graspldm_ros/model/grasp_critic.h) of an existing GraspLDM model
// folder on a dataset written by generate_dataset and writes MODEL_DIR/{critic.yaml, critic.pt,
// critic_training.csv, critic_validation.csv, plots/critic_*.png}; GraspLdm::load uses it from
// then on. --resume continues from MODEL_DIR/checkpoint/critic_checkpoint.pt after a kill.
// --generated adds generated grasps re-labelled in physics (evaluate_generator's grasps.csv; see
// critic_trainer.h), train-split rows for training, val-split rows for validation.
#include <iostream>
#include <string>
#include <vector>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/model/critic_trainer.h"
#include "graspldm_ros/model/grasp_ldm.h"

namespace cli = graspldm_ros::core::cli;

namespace {}  // namespace

int main(int argc, char** argv) {
  namespace m = graspldm_ros::model;
  std::string config_path, data_dir, model_dir, command;
  bool resume = false;
  int steps = -1, threads = -1;
  std::string urdf_dir;
  std::vector<std::string> generated;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  cli::Parser cli(
      "train_critic",
      "Trains the local grasp critic of an existing GraspLDM model folder on a dataset written "
      "by generate_dataset; writes critic.yaml, critic.pt, the critic CSV logs and plots there.");
  cli.config(config_path, "critic training config (config/tools/critic_panda.yaml, ...)")
      .required();
  cli.add("--data", data_dir, "dataset folder written by generate_dataset", "DATASET_DIR")
      .required();
  cli.add("--model", model_dir, "model folder the critic is added to", "MODEL_DIR").required();
  cli.resume(resume, "continue from MODEL_DIR/checkpoint/critic_checkpoint.pt after a kill");
  cli.add("--steps", steps, "training steps", 0).defaultText("from --config");
  cli.jobs(threads, "torch threads").defaultText("from --config").alias("--threads");
  cli.add("--generated", generated,
          "generated grasps re-labelled in physics (evaluate_generator's grasps.csv)",
          "GRASPS.csv");
  cli.add("--urdf-dir", urdf_dir, "gripper URDF folder", "DIR").defaultText("from --config");
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  try {
    m::CriticTrainConfig config = m::readCriticTrainConfig(config_path);
    if (steps >= 0) config.steps = steps;
    if (threads > 0) config.threads = threads;
    if (!urdf_dir.empty()) config.urdf_dir = urdf_dir;
    for (const auto& g : generated) config.generated.push_back(g);
    int skipped = 0;
    const m::TrainingSet data = m::loadTrainingSet(data_dir, &skipped);
    std::cerr << "[train_critic] dataset " << data_dir << ": " << data.train.size() << " train, "
              << data.val.size() << " val objects\n";
    m::TrainOptions options;
    options.resume = resume;
    options.command_line = command;
    const m::CriticTrainSummary s = m::trainCritic(config, data, model_dir, options);
    const auto& v = s.validation;
    std::cout << "critic: " << model_dir << "/critic.pt (" << s.num_parameters << " parameters)\n"
              << "steps: " << s.steps << ", " << s.steps_per_s << " steps/s, loss " << s.first_loss
              << " -> " << s.last_loss << "\n"
              << "validation: loss " << v.loss << ", accuracy " << v.accuracy << ", top-10 success "
              << v.top10 << " (base rate " << v.base_rate << ")\n"
              << "generated val grasps: loss " << v.generated_loss << ", accuracy "
              << v.generated_accuracy << ", top-10 success " << v.generated_top10 << " (base rate "
              << v.generated_base_rate << ")\n"
              << "total " << s.seconds << " s\n";
  } catch (const std::exception& e) {
    std::cerr << "train_critic: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
