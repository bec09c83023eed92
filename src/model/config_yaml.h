// Optional-key reader shared by the model config (model_config.cpp) and the training config
// (trainer.cpp): both throw ModelError "<context><key>: <yaml error>" for a value of the wrong
// type and leave the default when the key is absent. Internal to src/model.
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

#include "graspldm_ros/model/grasp_ldm.h"

namespace graspldm_ros::model::detail {

template <typename T>
void readKey(const YAML::Node& node, const std::string& key, T& value, const std::string& context) {
  const YAML::Node child = node[key];
  if (!child) return;
  try {
    value = child.as<T>();
  } catch (const YAML::Exception& e) {
    throw ModelError(context + key + ": " + e.what());
  }
}

}  // namespace graspldm_ros::model::detail
