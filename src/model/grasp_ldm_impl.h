// What GraspLdm hides behind its pimpl (internal: includes torch). Training builds a model with
// GraspLdm::createUntrained, trains `net` in place and writes it with GraspLdm::save.
#pragma once

#include "graspldm_ros/model/grasp_ldm.h"
#include "networks.h"

namespace graspldm_ros::model {

struct GraspLdm::Impl {
  explicit Impl(const ModelConfig& config);
  /// Refreshes `info` from `config` and the network (after training changed provenance).
  void updateInfo();

  ModelConfig config;
  ModelInfo info;
  GraspLdmNet net{nullptr};
  DiffusionSchedule schedule;
  /// The optional local critic (critic.yaml + critic.pt in the model folder).
  bool has_critic = false;
  CriticConfig critic_config;
  GraspCritic critic{nullptr};
};

/// Writes `model_dir`/critic.yaml and critic.pt (each atomically). Throws ModelError.
void saveCritic(const std::string& model_dir, GraspCritic& critic, const CriticConfig& config);

/// Decoder output [1, n, ·] → grasps in the cloud's input frame (centre = PreparedCloud::centre).
std::vector<core::Grasp> decodedToGrasps(const DecodedGrasps& decoded,
                                         const Eigen::Vector3d& centre, const ModelConfig& config);

}  // namespace graspldm_ros::model
