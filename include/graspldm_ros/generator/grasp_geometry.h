// What a grasp looks like to rviz and to a motion planner, ROS-free:
//   - gripperOutline(): the line segments of a gripper-shaped marker (palm bar, two fingers at
//     the grasp width, approach stem), which generator_node turns into one LINE_LIST per grasp;
//   - confidenceColour(): red (0) → yellow → green (1);
//   - PlannerGrasp: the fields of moveit_msgs/Grasp (moveit_msgs is not packaged for Debian),
//     filled from a grasp so a MoveIt user can copy them over one by one
//     (docs/generator.md).
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"

namespace graspldm_ros::generator {

/// Heights (grasp frame z, m) of the outline, taken from a gripper model.
struct OutlineDimensions {
  double stem_start = 0.0;  ///< base of the approach stem (the gripper base, z = 0)
  double palm = 0.0;        ///< where the fingers start (palm bar)
  double fingertip = 0.0;   ///< far end of the pads
};

/// Palm at the lowest z of the finger links' collision boxes, fingertips at the highest (Panda:
/// 0.0584 / 0.1129 m).
OutlineDimensions outlineDimensions(const core::GripperModel& gripper);

/// Segments (pairs of points) of the outline in the frame of grasp.pose: stem from the base to
/// the palm, the palm bar between the fingers, and the two fingers at ±width/2 along x up to the
/// fingertips. 4 segments; width is clamped at 0.
std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> gripperOutline(
    const core::Grasp& grasp, const OutlineDimensions& dimensions);

/// RGB in [0, 1]: red at 0, yellow at 0.5, green at 1 (clamped; NaN → grey).
Eigen::Vector3f confidenceColour(double confidence);

/// moveit_msgs/Grasp, field for field (without the ROS types). Poses are in the frame of the
/// grasp array; directions are in the gripper's grasp frame (+z approach), as moveit_msgs'
/// GripperTranslation.direction with header.frame_id = the end-effector (grasp) frame.
struct PlannerGrasp {
  std::string id;
  /// moveit_msgs/Grasp.grasp_pose: pose of the gripper base frame (the project convention; use
  /// tcp_pose when the end-effector link of the MoveIt group is the TCP).
  Eigen::Isometry3d grasp_pose = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d tcp_pose = Eigen::Isometry3d::Identity();  ///< not in moveit_msgs; handy
  double grasp_quality = 0.0;                                  ///< the confidence

  /// pre_grasp_approach: move along +z of the grasp frame by desired_distance (≥ min_distance).
  Eigen::Vector3d pre_grasp_approach_direction = Eigen::Vector3d::UnitZ();
  double pre_grasp_approach_desired_distance = 0.0;
  double pre_grasp_approach_min_distance = 0.0;
  /// post_grasp_retreat: lift along +z of the planning frame (world up), desired / min.
  Eigen::Vector3d post_grasp_retreat_direction = Eigen::Vector3d::UnitZ();
  double post_grasp_retreat_desired_distance = 0.0;
  double post_grasp_retreat_min_distance = 0.0;

  /// pre_grasp_posture / grasp_posture (trajectory_msgs/JointTrajectory with one point):
  /// finger joint positions, fully open before the approach and at the grasp width to close.
  std::map<std::string, double> pre_grasp_posture;
  std::map<std::string, double> grasp_posture;
  double max_contact_force = 0.0;  ///< N, the driving finger joint's effort limit
};

struct PlannerGraspOptions {
  double approach_distance = 0.10;      ///< m, desired
  double approach_min_distance = 0.05;  ///< m (VGN's 5 cm pre-grasp)
  double retreat_distance = 0.10;
  double retreat_min_distance = 0.05;
};

/// Fills a PlannerGrasp; the width is clamped into the gripper's range for the posture.
PlannerGrasp toPlannerGrasp(const core::Grasp& grasp, const core::GripperModel& gripper,
                            const std::string& id, const PlannerGraspOptions& options = {});

}  // namespace graspldm_ros::generator
