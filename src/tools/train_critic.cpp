// train_critic --config config/tools/critic_panda.yaml --data DATASET_DIR --model MODEL_DIR [--resume]
//              [--steps N] [--threads N] [--generated GRASPS.csv ...] [--urdf-dir DIR]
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

#include "graspldm_ros/core/cli_numbers.h"
#include "graspldm_ros/model/critic_trainer.h"
#include "graspldm_ros/model/grasp_ldm.h"

namespace {

int usage(const char* argv0) {
  std::cerr << "usage: " << argv0
            << " --config FILE --data DATASET_DIR --model MODEL_DIR [--resume] [--steps N]"
               " [--threads N]\n"
               "       [--generated GRASPS.csv ...] [--urdf-dir DIR]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  namespace m = graspldm_ros::model;
  namespace cli = graspldm_ros::core::cli;
  std::string config_path, data_dir, model_dir, command;
  bool resume = false;
  int steps = -1, threads = -1;
  std::string urdf_dir;
  std::vector<std::string> generated;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--config") config_path = cli::requireFile(a, value());
      else if (a == "--data") data_dir = value();
      else if (a == "--model") model_dir = value();
      else if (a == "--resume") resume = true;
      else if (a == "--steps") steps = cli::parseInt(a, value(), 0);
      else if (a == "--threads") threads = cli::parseInt(a, value(), 1);
      else if (a == "--generated") generated.push_back(value());
      else if (a == "--urdf-dir") urdf_dir = value();
      else if (a == "-h" || a == "--help") return usage(argv[0]), 0;
      else {
        std::cerr << "unknown argument " << a << "\n";
        return usage(argv[0]);
      }
    } catch (const std::exception& e) {
      std::cerr << e.what() << "\n";
      return usage(argv[0]);
    }
  }
  if (config_path.empty() || data_dir.empty() || model_dir.empty()) return usage(argv[0]);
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
