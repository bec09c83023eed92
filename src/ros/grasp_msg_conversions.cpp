#include "graspldm_ros/ros/grasp_msg_conversions.h"

#include <cmath>
#include <limits>

#include <tf2_eigen/tf2_eigen.h>

namespace graspldm_ros {
namespace conversions {

geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& pose) { return tf2::toMsg(pose); }

Eigen::Isometry3d fromPoseMsg(const geometry_msgs::Pose& pose) {
  const Eigen::Vector4d q(pose.orientation.x, pose.orientation.y, pose.orientation.z,
                          pose.orientation.w);
  const Eigen::Vector3d t(pose.position.x, pose.position.y, pose.position.z);
  if (!q.allFinite() || !t.allFinite()) throw core::GraspError("pose has non-finite entries");
  if (q.norm() < 1e-6) throw core::GraspError("pose quaternion is zero");
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
  out.translation() = t;
  return out;
}

graspldm_ros::Grasp toMsg(const core::Grasp& grasp, const std::vector<std::string>& quality_names) {
  graspldm_ros::Grasp msg;
  msg.pose = toPoseMsg(grasp.pose);
  msg.width = static_cast<float>(grasp.width);
  msg.confidence = static_cast<float>(grasp.confidence);
  msg.qualities.reserve(quality_names.size());
  for (const auto& name : quality_names) {
    const auto it = grasp.qualities.find(name);
    msg.qualities.push_back(it == grasp.qualities.end() ? std::numeric_limits<float>::quiet_NaN()
                                                        : static_cast<float>(it->second));
  }
  return msg;
}

core::Grasp fromMsg(const graspldm_ros::Grasp& msg, const std::vector<std::string>& quality_names) {
  if (msg.qualities.size() != quality_names.size() && !msg.qualities.empty()) {
    throw core::GraspError("grasp has " + std::to_string(msg.qualities.size()) + " qualities but " +
                           std::to_string(quality_names.size()) + " quality names");
  }
  core::Grasp grasp;
  grasp.pose = fromPoseMsg(msg.pose);
  grasp.width = msg.width;
  grasp.confidence = msg.confidence;
  for (size_t i = 0; i < msg.qualities.size(); ++i) {
    if (std::isfinite(msg.qualities[i])) grasp.qualities[quality_names[i]] = msg.qualities[i];
  }
  return grasp;
}

graspldm_ros::GraspArray toMsg(const std::vector<core::Grasp>& grasps,
                               const std::vector<std::string>& quality_names,
                               const std::string& gripper, const std_msgs::Header& header) {
  graspldm_ros::GraspArray msg;
  msg.header = header;
  msg.gripper = gripper;
  msg.quality_names = quality_names;
  msg.grasps.reserve(grasps.size());
  for (const auto& grasp : grasps) msg.grasps.push_back(toMsg(grasp, quality_names));
  return msg;
}

std::vector<core::Grasp> fromMsg(const graspldm_ros::GraspArray& msg) {
  std::vector<core::Grasp> grasps;
  grasps.reserve(msg.grasps.size());
  for (const auto& grasp : msg.grasps) grasps.push_back(fromMsg(grasp, msg.quality_names));
  return grasps;
}

geometry_msgs::PoseStamped toPoseStamped(const graspldm_ros::Grasp& grasp,
                                         const std_msgs::Header& header) {
  geometry_msgs::PoseStamped out;
  out.header = header;
  out.pose = grasp.pose;
  return out;
}

geometry_msgs::PoseStamped toTcpPoseStamped(const graspldm_ros::Grasp& grasp,
                                            const std_msgs::Header& header, double tcp_depth) {
  geometry_msgs::PoseStamped out;
  out.header = header;
  out.pose = toPoseMsg(core::tcpPose(fromPoseMsg(grasp.pose), tcp_depth));
  return out;
}

geometry_msgs::PoseStamped toPreGraspPoseStamped(const graspldm_ros::Grasp& grasp,
                                                 const std_msgs::Header& header, double distance) {
  return toTcpPoseStamped(grasp, header, -distance);
}

}  // namespace conversions
}  // namespace graspldm_ros
