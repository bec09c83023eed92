// Architecture, normalisation and provenance of a GraspLDM model: what `model.yaml` holds.
//
// Every number that the networks or the pre-/post-processing depend on lives here, so a model
// directory is self-describing: GraspLdm::load rebuilds the networks from this file and then reads
// the weights. Training writes it (with the dataset manifest, seed and command line under
// `training:`). torch-free and ROS-free.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace graspldm_ros::model {

/// PointNet++-style set abstraction encoder (two SA levels + global MLP, max pooling).
struct EncoderConfig {
  int num_points = 512;     ///< points kept by farthest-point sampling
  int min_points = 32;      ///< fewer finite input points → ModelError
  int sa1_centroids = 128;  ///< level-1 centroids (FPS over the kept points)
  int sa1_neighbours = 16;  ///< kNN group size at level 1
  std::vector<int> sa1_mlp{64, 64, 128};
  int sa2_centroids = 32;
  int sa2_neighbours = 16;
  std::vector<int> sa2_mlp{128, 128, 256};
  std::vector<int> global_mlp{256, 512};
  int shape_latent = 256;
};

/// Grasp VAE: residual MLP blocks with FiLM conditioning on the shape latent.
struct VaeConfig {
  int hidden = 256;
  int encoder_blocks = 2;
  int decoder_blocks = 3;
  int latent = 16;
};

/// Latent diffusion: noise-predicting residual MLP conditioned on time and shape.
struct DiffusionConfig {
  int steps = 1000;
  std::string schedule = "cosine";  ///< "cosine" | "linear" (beta_start → beta_end)
  double beta_start = 5e-5;         ///< linear schedule only
  double beta_end = 1e-3;
  int hidden = 256;
  int blocks = 3;
  int time_features = 64;  ///< sinusoidal features of t
  /// Diffusion runs on standardised latents ((μ − mean) / std over the training set); the
  /// predicted clean latent is clipped to ±clip in that space.
  double clip = 3.0;
};

struct ModelConfig {
  std::string gripper = "panda";
  double tcp_depth = 0.1034;  ///< grasps are learned at the TCP (pad centre), see docs/model.md
  double min_width = 0.0;
  double max_width = 0.08;
  double position_scale = 0.1;  ///< m: cloud and TCP positions are divided by this
  std::string rotation = "6d";  ///< "6d" | "mrp"
  double mrp_scale = 0.5;       ///< MRP divided by this (as in the reference)
  EncoderConfig encoder;
  VaeConfig vae;
  DiffusionConfig diffusion;
  /// Regressed qualities (epsilon, volume, distance_to_center) are standardised with these;
  /// probabilities (object_in_gripper, force_closure) use mean 0, std 1. Order: qualityNames().
  std::vector<double> quality_mean{0, 0, 0, 0, 0};
  std::vector<double> quality_std{1, 1, 1, 1, 1};
  /// Free-form provenance written under `training:` (dataset, manifest, seed, command, ...).
  std::map<std::string, std::string> training;

  /// Size of the grasp vector the VAE encodes: 3 (TCP) + 6 (6D) or 3 (MRP).
  int graspDim() const { return rotation == "mrp" ? 6 : 9; }
  /// Throws ModelError for inconsistent values (e.g. more centroids than points).
  void validate() const;
};

/// Which qualities are probabilities (sigmoid of a logit, BCE) rather than regressions.
bool qualityIsProbability(int index);

/// Throws ModelError naming the key (and line) for an unknown key or a value of the wrong type,
/// and for an inconsistent config. Keys that are absent from the node keep their defaults.
ModelConfig modelConfigFromYaml(const YAML::Node& node, ModelConfig defaults = {});
/// Reads `path` (a model.yaml): throws ModelError naming the file (and the key and line, for an
/// unknown key or a value of the wrong type).
ModelConfig readModelConfig(const std::string& path);
/// The YAML text of model.yaml (architecture, normalisation, gripper, training provenance).
std::string modelConfigToYaml(const ModelConfig& config);
/// Writes model.yaml atomically (temporary file, then rename).
void writeModelConfig(const std::string& path, const ModelConfig& config);

}  // namespace graspldm_ros::model
