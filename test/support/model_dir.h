// The rostests that need generator_node's trained model skip, with the same reason, without one.
#pragma once

#include <filesystem>
#include <string>

#include <ros/ros.h>

namespace graspldm_ros::test_support {

/// The test node's private `model` parameter (the launch file's model:=DIR), "" when unset.
inline std::string modelParam() {
  std::string dir;
  ros::NodeHandle("~").param<std::string>("model", dir, "");
  return dir;
}

/// Empty when `model_dir` holds a trained model, else the reason to skip.
inline std::string missingModelReason(const std::string& model_dir) {
  if (std::filesystem::exists(model_dir + "/model.yaml")) return "";
  return "no trained model at '" + model_dir +
         "' (generator_node exits without one; models/panda is shipped by the lead)";
}

}  // namespace graspldm_ros::test_support
