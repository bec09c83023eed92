// Training of the planar grasp-map networks (planar/planar_network.h) on a planar dataset
// (docs/planar.md "Training"): ground-truth maps from planar/grasp_maps.h at the network's
// resolution, N × (L(Q) + L(cos) + L(sin) + L(W)) with MSE or smooth L1 (the cos, sin and W
// terms weighted per pixel by the true Q with the positional loss), Adam, the rectangle metric
// of the top-1 grasp on the validation split after each epoch and early stopping on its IoU-Avg.
//
// Output folder: config.yaml (the resolved config) + weights.pt (the best epoch's weights; a
// model folder for NetworkPredictor::load and makePlanarPredictor), training.csv (every loss term
// and validation metric per epoch), plots/loss.png, plots/validation.png and
// checkpoint/checkpoint.pt (weights, Adam state and the run's counters after the last finished
// epoch, written atomically). A resumed run starts after that epoch and gives the same result
// as an uninterrupted one: each epoch's image order and augmentation come from (seed, epoch).
// ROS-free, torch-free interface.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "graspldm_ros/planar/planar_network.h"
#include "graspldm_ros/planar/rectangle_metric.h"

namespace graspldm_ros::planar {

struct PlanarTrainOptions {
  /// Continue after out_dir/checkpoint's epoch; without a checkpoint (killed before the
  /// first epoch ended) the run starts from epoch 1.
  bool resume = false;
  std::ostream* log = nullptr;  ///< progress and messages (std::cerr when null)
  bool progress = true;
  bool plots = true;
  /// Stop after this many epochs of this run, as if killed there (tests of resume); < 0: off.
  int stop_after_epochs = -1;
  std::string command_line;  ///< printed at the start
};

/// One row of training.csv.
struct PlanarEpochRecord {
  int epoch = 0;
  int images = 0;        ///< training images this epoch
  double seconds = 0.0;  ///< wall time of the epoch (training + validation)
  double train_s_per_image = 0.0;
  double loss = 0.0, loss_q = 0.0, loss_cos = 0.0, loss_sin = 0.0, loss_w = 0.0;
  double val_loss = 0.0;
  RectangleAccuracy val;  ///< top-1 accuracy at 25/30/50/75 % and IoU-Avg
  bool best = false;
};

struct PlanarTrainSummary {
  std::vector<PlanarEpochRecord> epochs;  ///< every finished epoch, resumed ones included
  int best_epoch = 0;
  double best_iou_avg = 0.0;
  int train_images = 0, val_images = 0;
  std::int64_t parameters = 0;
  double seconds = 0.0;     ///< wall time of all epochs, over resumes
  bool stopped = false;     ///< ended by stop_after_epochs (the run is not finished)
  std::string stop_reason;  ///< "epochs", "early stop", "time budget", "interrupted"
};

/// Trains (or resumes) and writes the model folder. Throws PlanarNetworkError (bad config, out
/// folder holding another run, no training images) and PlanarDatasetError.
PlanarTrainSummary trainPlanar(const PlanarModelConfig& config, const std::string& data_dir,
                               const std::string& out_dir, const PlanarTrainOptions& options = {});

}  // namespace graspldm_ros::planar
