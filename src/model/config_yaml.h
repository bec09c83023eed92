// YAML helpers shared by the model config (model_config.cpp), the training configs (trainer.cpp,
// critic_trainer.cpp) and the critic config (grasp_critic.cpp): the strict map reader of
// core/yaml_util.h throwing ModelError, the readers of the sections that several configs share,
// and an atomic text writer. Internal to src/model.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "graspldm_ros/core/yaml_util.h"
#include "graspldm_ros/model/grasp_critic.h"
#include "graspldm_ros/model/grasp_ldm.h"
#include "graspldm_ros/model/model_config.h"

namespace graspldm_ros::model::detail {

/// A config mapping read strictly: unknown keys and values of the wrong type throw ModelError
/// "<prefix> <file>:<line>: …".
using ConfigMap = core::yaml::Map<ModelError>;

/// The top-level map of `path`; a missing file, invalid YAML or an empty file throws ModelError
/// naming the path.
ConfigMap loadConfigMap(const std::string& path, const std::string& prefix);

/// The keys of a model config (model.yaml, or a training config's `model:`) over `config`; keys
/// left out keep their values. Does not validate.
void readModelKeys(ConfigMap& node, ModelConfig& config);

/// The keys of `node` that name critic settings (crop box, layers, gripper geometry) over
/// `config`; keys left out keep their values. Does not validate.
void readCriticKeys(ConfigMap& node, CriticConfig& config);

/// The `logging:` section the training and the critic training configs share (log_every,
/// checkpoint_every, validation_every, val_views_per_object, val_grasps_per_view), when present.
/// Its unknown keys are reported by `node`'s finish().
template <typename Config>
void readLoggingKeys(ConfigMap& node, Config& c) {
  if (!node.has("logging")) return;
  ConfigMap l = node.section("logging");
  l.read("log_every", c.log_every);
  l.read("checkpoint_every", c.checkpoint_every);
  l.read("validation_every", c.validation_every);
  l.read("val_views_per_object", c.val_views_per_object);
  l.read("val_grasps_per_view", c.val_grasps_per_view);  // checked by the parent's finish()
}

/// Writes `text` to `path` through a temporary file and a rename (a crash never leaves half a
/// file); throws ModelError naming the file.
void writeTextAtomically(const std::string& path, const std::string& text);

/// A flow sequence `[a, b, c]` (lists of layer widths, per-quality values).
template <typename Values>
void emitFlow(YAML::Emitter& out, const Values& values) {
  out << YAML::Flow << YAML::BeginSeq;
  for (const auto& v : values) out << v;
  out << YAML::EndSeq;
}

}  // namespace graspldm_ros::model::detail
