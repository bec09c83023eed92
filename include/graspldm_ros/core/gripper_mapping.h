// Panda ↔ WidowX: moving a grasp from one gripper to another.
#pragma once

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"

namespace graspldm_ros {
namespace core {

/// Re-targets a grasp planned for `from` to `to`. Both grasp poses are in the project
/// convention (+z approach, +x closing), so only the depth of the TCP differs: the TCP pose is
/// kept, the base slides along the approach axis and the width is clamped to `to`'s range.
/// The URDF base pose of the target is `mapped.pose * to.graspFrameInBase().inverse()`.
Grasp mapGraspToGripper(const Grasp& grasp, const GripperModel& from, const GripperModel& to);

/// Pose of the gripper's URDF base link for a grasp pose in the project convention.
Eigen::Isometry3d urdfBasePose(const Grasp& grasp, const GripperModel& gripper);

}  // namespace core
}  // namespace graspldm_ros
