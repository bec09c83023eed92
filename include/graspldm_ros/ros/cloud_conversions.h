// sensor_msgs/PointCloud2 ↔ Eigen point matrices, without PCL in the node's translation unit.
#pragma once

#include <Eigen/Core>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>

namespace graspldm_ros {
namespace conversions {

/// Unorganised float32 x, y, z cloud (height 1) from a 3×N matrix; NaN columns are kept.
sensor_msgs::PointCloud2 toPointCloud2(const Eigen::Matrix3Xf& points,
                                       const std_msgs::Header& header);

/// The finite x, y, z points of any cloud (organised or not, float32 or float64 fields, any
/// point step). Throws std::invalid_argument when the cloud lacks x, y or z fields or its data
/// is shorter than width × height × point_step.
Eigen::Matrix3Xf fromPointCloud2(const sensor_msgs::PointCloud2& cloud);

}  // namespace conversions
}  // namespace graspldm_ros
