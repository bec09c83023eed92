// Grasps as rviz markers, the same for every node that publishes grasps: DELETEALL, then one
// gripper-shaped LINE_LIST per grasp (generator/grasp_geometry.h: stem, palm bar, two fingers at
// the grasp's width), red → green by confidence.
#pragma once

#include <vector>

#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/generator/grasp_geometry.h"

namespace graspldm_ros::conversions {

/// Markers in `header`'s frame (the grasps' frame), namespace "grasps", ids 0 .. N − 1.
visualization_msgs::MarkerArray graspMarkers(const std::vector<core::Grasp>& grasps,
                                             const generator::OutlineDimensions& outline,
                                             const std_msgs::Header& header, double line_width);

}  // namespace graspldm_ros::conversions
