// train_planar: trains a planar grasp-map network (GG-CNN2, GR-ConvNet, UNet) on a planar
// dataset and writes a model folder that evaluate_planar --model and makePlanarPredictor load
// (planar/planar_training.h; docs/planar.md "Training"). `train_planar --help` lists the options.
#include <iostream>
#include <string>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/planar/planar_network.h"
#include "graspldm_ros/planar/planar_training.h"

namespace {
namespace cli = graspldm_ros::core::cli;
namespace planar = graspldm_ros::planar;
}  // namespace

int main(int argc, char** argv) {
  std::string config_path, data_dir, out_dir, map;
  bool resume = false;
  int epochs = 0, threads = 0, images_per_epoch = -1;
  double sigma = 0.0, max_minutes = -1.0;
  cli::Parser cli(
      "train_planar",
      "Trains a planar grasp-map network on a planar dataset (generate_planar_dataset): "
      "Q, cos 2θ, sin 2θ and W maps per angle bin from the depth image, validation "
      "IoU of the top-1 grasp per epoch with early stopping; writes config.yaml, "
      "weights.pt, training.csv, plots/ and checkpoint/ into --out.");
  cli.config(config_path,
             "network config (config/tools/planar_ggcnn2.yaml, planar_grconvnet.yaml, "
             "planar_unet.yaml)")
      .required();
  cli.add("--data", data_dir, "planar dataset folder", "DIR").required();
  cli.out(out_dir, "model folder").required();
  cli.resume(resume, "continue from DIR/checkpoint/checkpoint.pt after a kill");
  cli.add("--map", map, "ground-truth quality map instead of the config's", "binary|soft|strong");
  cli.add("--sigma", sigma, "Gaussian sigma of soft / strong maps instead of the config's", 0.0)
      .defaultText("from --config");
  cli.add("--epochs", epochs, "epochs", 0).defaultText("from --config");
  cli.add("--images-per-epoch", images_per_epoch, "random train images per epoch (0: all)", 0)
      .defaultText("from --config");
  cli.add("--max-minutes", max_minutes, "stop after the epoch that passes this wall time (0: none)",
          0.0)
      .defaultText("from --config");
  cli.jobs(threads, "torch threads").defaultText("from --config").alias("--threads");
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  try {
    planar::PlanarModelConfig config = planar::PlanarModelConfig::fromYaml(config_path);
    if (!map.empty()) {
      try {
        config.maps.map = planar::qualityMapFromName(map);
      } catch (const std::exception& e) {
        return cli.fail(std::string("--map: ") + e.what());
      }
      if (sigma <= 0.0) config.maps.sigma.reset();  // the new map's default
    }
    if (sigma > 0.0) config.maps.sigma = sigma;
    if (epochs > 0) config.training.epochs = epochs;
    if (images_per_epoch >= 0) config.training.images_per_epoch = images_per_epoch;
    if (max_minutes >= 0.0) config.training.max_minutes = max_minutes;
    if (threads > 0) config.training.threads = threads;
    config.validate();
    planar::PlanarTrainOptions options;
    options.resume = resume;
    options.command_line = command;
    const auto s = planar::trainPlanar(config, data_dir, out_dir, options);
    std::cout << "model: " << out_dir << " (" << s.parameters << " parameters), " << s.epochs.size()
              << " epochs (" << s.stop_reason << "), best val IoU-Avg " << 100.0 * s.best_iou_avg
              << " % at epoch " << s.best_epoch << ", " << s.seconds << " s\n";
  } catch (const std::exception& e) {
    std::cerr << "train_planar: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
