#include "graspldm_ros/generator/grasp_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace graspldm_ros::generator {

OutlineDimensions outlineDimensions(const core::GripperModel& gripper) {
  OutlineDimensions d;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const auto& pads = gripper.padLinks();
  for (const core::CollisionBox& box : gripper.collisionBoxes(gripper.maxOpening())) {
    if (box.link != pads[0] && box.link != pads[1]) continue;
    for (const Eigen::Vector3d& c : box.corners()) {
      lo = std::min(lo, c.z());
      hi = std::max(hi, c.z());
    }
  }
  if (!std::isfinite(lo)) {  // a model always has pads; keep a sane outline regardless
    lo = 0.5 * gripper.tcpDepth();
    hi = gripper.tcpDepth();
  }
  d.palm = lo;
  d.fingertip = hi;
  return d;
}

std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> gripperOutline(
    const core::Grasp& grasp, const OutlineDimensions& dim) {
  const double half = 0.5 * std::max(grasp.width, 0.0);
  const Eigen::Isometry3d& T = grasp.pose;
  auto p = [&](double x, double z) -> Eigen::Vector3d { return T * Eigen::Vector3d(x, 0.0, z); };
  return {
      {p(0, dim.stem_start), p(0, dim.palm)},         // approach stem
      {p(-half, dim.palm), p(half, dim.palm)},        // palm bar
      {p(half, dim.palm), p(half, dim.fingertip)},    // +x finger
      {p(-half, dim.palm), p(-half, dim.fingertip)},  // −x finger
  };
}

Eigen::Vector3f confidenceColour(double confidence) {
  if (std::isnan(confidence)) return {0.5f, 0.5f, 0.5f};
  const float c = static_cast<float>(std::clamp(confidence, 0.0, 1.0));
  // Through yellow rather than a dull brown midpoint: red rises to 1 first, then green takes over.
  return {std::min(1.0f, 2.0f * (1.0f - c)), std::min(1.0f, 2.0f * c), 0.0f};
}

PlannerGrasp toPlannerGrasp(const core::Grasp& grasp, const core::GripperModel& gripper,
                            const std::string& id, const PlannerGraspOptions& options) {
  PlannerGrasp out;
  out.id = id;
  out.grasp_pose = grasp.pose;
  out.tcp_pose = core::tcpPose(grasp.pose, gripper.tcpDepth());
  out.grasp_quality = grasp.confidence;
  out.pre_grasp_approach_direction = core::GripperModel::approachAxis();
  out.pre_grasp_approach_desired_distance = options.approach_distance;
  out.pre_grasp_approach_min_distance = options.approach_min_distance;
  out.post_grasp_retreat_direction = Eigen::Vector3d::UnitZ();
  out.post_grasp_retreat_desired_distance = options.retreat_distance;
  out.post_grasp_retreat_min_distance = options.retreat_min_distance;
  out.pre_grasp_posture = gripper.jointPositions(gripper.maxOpening());
  const double width =
      std::isfinite(grasp.width) ? gripper.clampOpening(grasp.width) : gripper.maxOpening();
  out.grasp_posture = gripper.jointPositions(width);
  out.max_contact_force = gripper.drivingJoint().effort;
  return out;
}

}  // namespace graspldm_ros::generator
