// The loop behind evaluate_generator: for every object of a dataset split and each of its first
// `views` partial views, generate grasps from the view cloud (world frame) with each sampler,
// re-label them with the GraspEvaluator (Bullet trial with the table, object placed at the
// view's world_from_object), map them into the mesh frame and write the report
// (generator_evaluation.h). ROS-free.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "graspldm_ros/generator/generator_evaluation.h"
#include "graspldm_ros/generator/grasp_generation.h"

namespace graspldm_ros::generator {

struct EvaluationConfig {
  std::string model_dir;
  std::string data_dir;
  std::string out_dir;
  std::vector<std::string> samplers{"ldm", "vae"};  ///< "ldm" (DDIM) and / or "vae"
  int num_grasps = 100;
  /// Rounds of num_grasps samples pooled before ranking; the num_grasps most confident are
  /// evaluated (GenerationOptions::sampling_rounds; 1 = every sample as drawn).
  int sampling_rounds = 1;
  int steps = 10;  ///< DDIM steps of the "ldm" sampler
  double temperature =
      GenerationOptions{}.temperature;  ///< initial-noise scale of the "ldm" sampler
  bool use_critic = true;               ///< confidence from the model's critic when it has one
  /// The model's libtorch reference forward (GenerationOptions::reference_forward), for A/B runs.
  bool reference_forward = false;
  /// Give the critic each view's camera position (a critic with view features uses it).
  bool use_camera = true;
  int refine_steps = 0;  ///< critic-gradient pose refinement steps (0 = off)
  /// Confidence averaged over moved copies of each grasp (count 0 = off).
  model::CriticPerturbation critic_perturbation;
  /// The generator's scene collision filter (GenerationOptions::filter_collisions) against the
  /// view's own cloud and the table (z = 0 of the world), before the best num_grasps are kept.
  bool filter_collisions = false;
  double point_radius = CollisionFilterOptions{}.point_radius;  ///< m, per view point (filter)
  std::string split = "test";
  int max_objects = -1;    ///< < 0: all
  int views = 2;           ///< first views per object; < 0: all
  std::uint64_t seed = 0;  ///< object o, view v, sampler s use seed + 1000 o + 10 v + s
  int jobs = 1;            ///< evaluator threads (results do not depend on it)
  int model_threads = 1;
  std::string urdf_dir;     ///< the package's urdf/
  std::string protocol;     ///< trial protocol YAML ("" = built-in defaults)
  bool run_physics = true;  ///< false (quick look): label = collision-free and force closure
  /// true: every grasp is tried from the gripper's maximum opening, as the dataset was labelled
  /// (ACRONYM) and as the pick pipeline executes (VGN), and where the evaluator checks the
  /// pre-grasp collision. false: the trial starts at the predicted width, which is the contact
  /// width the model learned; a few mm of error there put a finger into the object (measured:
  /// 43 % of the shipped model's grasps failed as "initial contact" that way).
  bool open_fully = true;
};

/// Runs the evaluation and writes the report; returns the metrics per sampler. Throws
/// std::runtime_error (model, dataset, I/O) with a message naming what is wrong.
std::vector<SamplerMetrics> runGeneratorEvaluation(const EvaluationConfig& config);

}  // namespace graspldm_ros::generator
