// YAML helpers shared by the model config (model_config.cpp), the training config (trainer.cpp)
// and the critic config (grasp_critic.cpp): an optional-key reader that throws ModelError
// "<context><key>: <yaml error>" for a value of the wrong type and leaves the default when the key
// is absent, a file loader with the same error style, and an atomic text writer. Internal to
// src/model.
#pragma once

#include <string>
#include <vector>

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

/// The YAML map in `path`; throws ModelError "cannot read PATH …" / "PATH: not valid YAML …".
YAML::Node loadYamlMap(const std::string& path);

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
