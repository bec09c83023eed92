// train --config config/tools/train_panda.yaml --data DATASET_DIR --out MODEL_DIR [--resume]
//       [--vae-steps N] [--ldm-steps N] [--jobs N]  (--help lists them)
//
// Two-stage GraspLDM training (VAE, then latent diffusion on the frozen VAE) on a dataset written
// by generate_dataset; writes MODEL_DIR/{model.yaml, weights.pt, training.csv, validation.csv,
// plots/}. --resume continues from MODEL_DIR/checkpoint/checkpoint.pt after a kill. The logic
// is in the model library (graspldm_ros/model/trainer.h); this only parses arguments.
#include <cstdlib>
#include <iostream>
#include <string>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/model/grasp_ldm.h"
#include "graspldm_ros/model/trainer.h"

namespace cli = graspldm_ros::core::cli;

namespace {}  // namespace

int main(int argc, char** argv) {
  namespace m = graspldm_ros::model;
  std::string config_path, data_dir, out_dir;
  bool resume = false;
  int vae_steps = -1, ldm_steps = -1, threads = -1;
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  cli::Parser cli(
      "train",
      "Two-stage GraspLDM training (VAE, then latent diffusion on the frozen VAE) on a dataset "
      "written by generate_dataset; writes model.yaml, weights.pt, training.csv, validation.csv "
      "and plots/ to --out.");
  cli.config(config_path, "training config (config/tools/train_panda.yaml, ...)").required();
  cli.add("--data", data_dir, "dataset folder written by generate_dataset", "DATASET_DIR")
      .required();
  cli.out(out_dir, "model folder").valueName("MODEL_DIR").required();
  cli.resume(resume, "continue from MODEL_DIR/checkpoint/checkpoint.pt after a kill");
  cli.add("--vae-steps", vae_steps, "VAE steps", 0).defaultText("from --config");
  cli.add("--ldm-steps", ldm_steps, "diffusion steps", 0).defaultText("from --config");
  cli.jobs(threads, "torch threads").defaultText("from --config").alias("--threads");
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  try {
    m::TrainConfig config = m::readTrainConfig(config_path);
    if (vae_steps >= 0) config.vae.steps = vae_steps;
    if (ldm_steps >= 0) config.ldm.steps = ldm_steps;
    if (threads > 0) config.threads = threads;
    config.model.training["train_config"] = config_path;
    int skipped = 0;
    const m::TrainingSet data = m::loadTrainingSet(data_dir, &skipped);
    std::cerr << "[train] dataset " << data_dir << ": " << data.train.size() << " train, "
              << data.val.size() << " val objects (" << skipped
              << " skipped: no views or no success)\n";
    m::TrainOptions options;
    options.resume = resume;
    options.command_line = command;
    const m::TrainSummary s = m::train(config, data, out_dir, options);
    std::cout << "model: " << out_dir << " (" << s.num_parameters << " parameters)\n"
              << "vae: " << s.vae_steps << " steps, " << s.vae_steps_per_s << " steps/s\n"
              << "ldm: " << s.ldm_steps << " steps, " << s.ldm_steps_per_s << " steps/s\n"
              << "validation: accuracy " << s.validation.accuracy << ", TCP error "
              << s.validation.translation_error_mm << " mm, rotation error "
              << s.validation.rotation_error_deg << " deg, denoising " << s.validation.denoising
              << ", DDIM-10 precision " << s.validation.generation_precision << " (VAE prior "
              << s.validation.vae_precision << ")\n"
              << "total " << s.seconds << " s\n";
  } catch (const std::exception& e) {
    std::cerr << "train: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
