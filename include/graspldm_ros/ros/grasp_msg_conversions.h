// Conversions between the ROS-free core::Grasp and the package's messages, plus the helpers a
// GPD / MoveIt user asks for (grasp → PoseStamped, TCP pose, pre-grasp pose).
#pragma once

#include <string>
#include <vector>

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/PoseStamped.h>
#include <std_msgs/Header.h>

#include "graspldm_ros/Grasp.h"
#include "graspldm_ros/GraspArray.h"
#include "graspldm_ros/core/grasp.h"

namespace graspldm_ros {
namespace conversions {

/// Isometry ↔ geometry_msgs/Pose (quaternion normalised on the way in).
geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& pose);
/// Throws core::GraspError for non-finite entries or a zero quaternion.
Eigen::Isometry3d fromPoseMsg(const geometry_msgs::Pose& pose);

/// core::Grasp → Grasp.msg; qualities are written in the order of `quality_names` (a quality
/// the grasp lacks becomes NaN, so a missing value is never mistaken for 0).
graspldm_ros::Grasp toMsg(const core::Grasp& grasp, const std::vector<std::string>& quality_names);
/// Grasp.msg → core::Grasp; throws core::GraspError when the qualities and names differ in size.
core::Grasp fromMsg(const graspldm_ros::Grasp& msg, const std::vector<std::string>& quality_names);

graspldm_ros::GraspArray toMsg(const std::vector<core::Grasp>& grasps,
                               const std::vector<std::string>& quality_names,
                               const std::string& gripper, const std_msgs::Header& header);
std::vector<core::Grasp> fromMsg(const graspldm_ros::GraspArray& msg);

/// Pose of the gripper base frame, stamped with the array's header.
geometry_msgs::PoseStamped toPoseStamped(const graspldm_ros::Grasp& grasp,
                                         const std_msgs::Header& header);
/// Pose of the point between the finger pads (tcp_depth along the approach axis).
geometry_msgs::PoseStamped toTcpPoseStamped(const graspldm_ros::Grasp& grasp,
                                            const std_msgs::Header& header, double tcp_depth);
/// Base pose moved back along the approach axis by `distance` (e.g. 0.05 m pre-grasp).
geometry_msgs::PoseStamped toPreGraspPoseStamped(const graspldm_ros::Grasp& grasp,
                                                 const std_msgs::Header& header, double distance);

}  // namespace conversions
}  // namespace graspldm_ros
