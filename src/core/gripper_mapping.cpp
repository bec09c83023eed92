#include "graspldm_ros/core/gripper_mapping.h"

namespace graspldm_ros {
namespace core {

Grasp mapGraspToGripper(const Grasp& grasp, const GripperModel& from, const GripperModel& to) {
  return mapGraspTcpDepth(grasp, from.tcpOffset().translation().z(),
                          to.tcpOffset().translation().z(), to.minOpening(), to.maxOpening());
}

Eigen::Isometry3d urdfBasePose(const Grasp& grasp, const GripperModel& gripper) {
  return grasp.pose * gripper.graspFrameInBase().inverse();
}

}  // namespace core
}  // namespace graspldm_ros
