// sensor_msgs/PointCloud2 ↔ Eigen point matrices, without PCL in the node's translation unit.
//
// fromPointCloud2 is the one reader of clouds that come from outside (service requests,
// topics): every node and tool reads clouds through it. It checks the layout against the data
// before touching a byte (fields, offsets, datatypes, counts, point_step, row_step, length, with
// 64-bit arithmetic so no product can wrap), converts big-endian data, and refuses clouds that
// are too large or hold points implausibly far away, so a hostile message gets an error message,
// never an out-of-bounds read or a cloud of garbage.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>

namespace graspldm_ros {
namespace conversions {

/// A cloud that cannot be read; the message says which field or size is wrong and is meant for
/// users (it never quotes the cloud's bytes).
class CloudError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct CloudLimits {
  /// width × height above this is refused (memory and time are linear in it).
  std::size_t max_points = 1000000;
  /// A finite point with a coordinate beyond ±max_range metres is refused: no depth sensor sees
  /// that far, and such values only poison the model's normalisation.
  double max_range = 100.0;
};

/// Unorganised float32 x, y, z cloud (height 1) from a 3×N matrix; NaN columns are kept.
sensor_msgs::PointCloud2 toPointCloud2(const Eigen::Matrix3Xf& points,
                                       const std_msgs::Header& header);

/// Empty when the layout of `cloud` is consistent (x, y, z present once each as float32 or
/// float64 inside point_step, row_step ≥ width × point_step, data length = row_step × height,
/// at most limits.max_points points), else the first problem found.
std::string cloudLayoutProblem(const sensor_msgs::PointCloud2& cloud,
                               const CloudLimits& limits = CloudLimits());

/// The finite x, y, z points of a cloud (organised or not, float32 or float64 fields, any
/// point step, either byte order); NaN / inf points are dropped. Throws CloudError for a layout
/// that cloudLayoutProblem reports, and for a finite point beyond limits.max_range.
Eigen::Matrix3Xf fromPointCloud2(const sensor_msgs::PointCloud2& cloud,
                                 const CloudLimits& limits = CloudLimits());

}  // namespace conversions
}  // namespace graspldm_ros
