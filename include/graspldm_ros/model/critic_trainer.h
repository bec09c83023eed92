// Training of the local grasp critic (grasp_critic.h) for an existing GraspLDM model folder
// (torch-free interface; src/model/critic_trainer.cpp holds the loop).
//
// Each batch draws (object, partial view, labelled grasp) triples from the dataset's train split,
// `success_fraction` of them successful, crops the view around the grasp and trains the critic
// with BCE; Adam, step LR, gradient clipping. Optionally a share of every batch comes from
// generated grasps re-labelled in physics (evaluate_generator's grasps.csv): the grasps the critic
// has to judge at run time lie within millimetres of labelled successes, a distribution the
// dataset's own failures (random and colliding candidates) do not show it. Validation on the val
// split: loss, accuracy at 0.5 and the success share of the 10 grasps per view that the critic
// ranks highest, for labelled and (when given) generated grasps. Writes into the
// model folder critic.yaml + critic.pt, critic_training.csv, critic_validation.csv,
// plots/critic_*.png and checkpoint/critic_checkpoint.pt (atomically every N steps; --resume
// continues from it after a kill, bit-identically: it also holds the random-number state).
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "graspldm_ros/model/grasp_critic.h"
#include "graspldm_ros/model/trainer.h"
#include "graspldm_ros/model/training_data.h"

namespace graspldm_ros::model {

struct CriticTrainConfig {
  CriticConfig critic;  ///< architecture and crop box (gripper geometry comes from the model)
  int threads = 1;
  std::uint64_t seed = 1;
  int steps = 6000;
  int batch = 128;  ///< grasps per step (each with its own object and view)
  double success_fraction = 0.5;
  double lr = 1e-3;
  std::vector<double> lr_milestones{0.6, 0.85};  ///< fractions of the steps
  double lr_gamma = 0.1;
  double grad_clip = 1.0;
  /// With critic.view_features: share of training grasps scored as if the camera were unknown,
  /// so that callers without a camera pose still get a working critic.
  double view_dropout = 0.1;
  /// With critic.collision_features: where the gripper's URDF is (GripperModel::load), whose
  /// open collision boxes are copied into critic.yaml.
  std::string urdf_dir = "urdf";
  int log_every = 10;
  int checkpoint_every = 250;
  int validation_every = 500;
  int val_views_per_object = 2;
  int val_grasps_per_view = 100;  ///< half successes, half failures where both exist
  /// evaluate_generator grasps.csv files (object, view, pose in the mesh frame, success): rows of
  /// train objects are trained on, rows of val objects validated on; others are ignored.
  std::vector<std::string> generated;
  double generated_fraction = 0.5;  ///< share of each batch drawn from them (when given)

  void validate() const;  ///< throws ModelError naming the key
};

/// Reads a critic_*.yaml (keys left out keep the defaults above; `critic:` as in critic.yaml).
CriticTrainConfig readCriticTrainConfig(const std::string& path);

struct CriticValidation {
  static constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();
  double loss = kNoValue;       ///< BCE
  double accuracy = kNoValue;   ///< at probability 0.5
  double top10 = kNoValue;      ///< success share of each view's 10 highest-ranked grasps
  double base_rate = kNoValue;  ///< success share of all validation grasps
  // The same on the generated grasps of val objects (NaN without any).
  double generated_loss = kNoValue, generated_accuracy = kNoValue, generated_top10 = kNoValue,
         generated_base_rate = kNoValue;
};

struct CriticTrainSummary {
  int steps = 0;
  double steps_per_s = 0, seconds = 0;
  double first_loss = CriticValidation::kNoValue, last_loss = CriticValidation::kNoValue;
  CriticValidation validation;  ///< at the end
  std::int64_t num_parameters = 0;
  bool stopped = false;  ///< ended by stop_after_steps (no critic.pt written)
};

/// Trains (or resumes) the critic of the model in `model_dir` (model.yaml must exist: gripper,
/// TCP depth and opening come from it) and writes critic.yaml + critic.pt there. Throws
/// ModelError.
CriticTrainSummary trainCritic(const CriticTrainConfig& config, const TrainingSet& data,
                               const std::string& model_dir, const TrainOptions& options = {});

}  // namespace graspldm_ros::model
