// Two-stage GraspLDM training (torch-free interface; src/model/trainer.cpp holds the loops).
//
// Stage 1 (VAE): point encoder + grasp VAE. Reconstruction (TCP, rotation — the nearer of the
// grasp and its 180° finger swap —, width) on successful grasps, KL with an annealed weight on
// all grasps, classification (focal / BCE) on successful AND failed grasps so that confidence can
// rank, quality regression. Stage 2 (LDM): the denoiser on standardised posterior means of
// successful grasps, with the stage-1 EMA networks frozen. Both: Adam, step LR, gradient
// clipping, EMA. Batches are B objects × G grasps with one random view per object and a random
// rotation about world z applied to cloud and grasps.
//
// Output folder: model.yaml + weights.pt (EMA weights; GraspLdm::load reads them),
// training.csv (one row per logged step, every loss term), validation.csv, plots/*.png and
// checkpoint/checkpoint.pt (written atomically every N steps and at the end; resume continues
// from it after a kill, bit-identically: it also holds the random-number and data-order state).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "graspldm_ros/model/model_config.h"
#include "graspldm_ros/model/training_data.h"

namespace graspldm_ros::model {

struct StageConfig {
  int steps = 1000;
  double lr = 1e-3;
  std::vector<double> lr_milestones{0.6, 0.85};  ///< fractions of the stage's steps
  double lr_gamma = 0.1;                         ///< LR factor at each milestone
  double grad_clip = 0.5;                        ///< max global gradient norm
  double ema = 0.995;                            ///< EMA decay of the weights
};

struct TrainConfig {
  ModelConfig model;  ///< architecture (normalisation is computed from the data)
  int threads = 2;
  std::uint64_t seed = 1;
  int objects_per_batch = 8;
  int grasps_per_object = 64;
  double success_fraction = 0.5;  ///< stage 1: share of successful grasps in a batch
  bool rotate_z = true;
  StageConfig vae, ldm;
  // Stage-1 loss.
  double translation_weight = 1.0;
  double rotation_weight = 1.0;
  double width_weight = 1.0;
  double kl_start = 1e-7;              ///< KL weight at step 0 …
  double kl_end = 1e-2;                ///< … rising log-linearly to this …
  double kl_anneal_fraction = 0.5;     ///< … over this share of the VAE steps
  double classification_weight = 1.0;  // 0.1 in the reference; 1.0 ranks far better (docs/model.md)
  std::string classification_loss = "focal";  ///< "focal" | "bce"
  double focal_alpha = 0.5;                   ///< weight of the positive class (0.5 = balanced)
  double focal_gamma = 2.0;
  double quality_weight = 0.1;
  // Bookkeeping.
  int log_every = 10;
  int checkpoint_every = 500;
  int validation_every = 0;  ///< 0: once per epoch (train views / objects_per_batch, ≥ 100 steps)
  int val_views_per_object = 2;
  int val_grasps_per_view = 64;

  void validate() const;  ///< throws ModelError naming the key
};

/// Reads a train_*.yaml (keys left out keep the defaults above; `model:` as in model.yaml).
/// Throws ModelError naming the file, key and line for a missing file, an unknown key or a value
/// of the wrong type (core/yaml_util.h), and naming the file for an inconsistent value.
TrainConfig readTrainConfig(const std::string& path);
TrainConfig trainConfigFromYamlString(const std::string& yaml);

struct TrainOptions {
  bool resume = false;
  std::string command_line;     ///< recorded in model.yaml
  std::ostream* log = nullptr;  ///< progress and messages (std::cerr when null)
  bool progress = true;
  bool plots = true;
  /// Stop after this many optimisation steps of this run, with a checkpoint but no model
  /// folder, as if killed there (tests of --resume; time-boxed runs). < 0: run to the end.
  int stop_after_steps = -1;
};

struct ValidationMetrics {
  static constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();  ///< not measured
  double accuracy = kNoValue;              ///< classification at confidence 0.5
  double reconstruction = kNoValue;        ///< training reconstruction loss with z = μ
  double translation_error_mm = kNoValue;  ///< TCP error of reconstructed successful grasps
  double rotation_error_deg = kNoValue;    ///< angle error (finger swap taken into account)
  double denoising = kNoValue;             ///< stage 2 only (NaN before)
  double generation_precision =
      kNoValue;  ///< stage 2: share of DDIM-10 samples within 2 cm / 30° of a success
  double vae_precision = kNoValue;  ///< the same for latents from the VAE prior N(0, I)
};

struct TrainSummary {
  int vae_steps = 0, ldm_steps = 0;
  double vae_steps_per_s = 0, ldm_steps_per_s = 0;
  double seconds = 0;
  /// Mean loss over the first and last logged intervals of each term (tests check the drop).
  std::map<std::string, double> first_loss, last_loss;
  ValidationMetrics validation;  ///< at the end (EMA weights)
  std::int64_t num_parameters = 0;
  bool stopped = false;  ///< ended by stop_after_steps (no model folder written)
};

/// Runs (or resumes) both stages and writes the model folder `out_dir`. Throws ModelError.
TrainSummary train(const TrainConfig& config, const TrainingSet& data, const std::string& out_dir,
                   const TrainOptions& options = {});

}  // namespace graspldm_ros::model
