// Depth image → organised point cloud, with depth_image_proc's semantics, in one pass.
//
// Pixel (u, v) = (column, row) with depth d (metres along the optical axis) back-projects to
//   x = (u − cx)·d/fx,  y = (v − cy)·d/fy,  z = d
// in the camera optical frame (z forward, x right, y down), exactly as depth_image_proc's
// point_cloud_xyz nodelet and sim::backProject() do (pixel centres at integer (u, v), see
// sim/pinhole_camera.h). Accepted encodings (docs/conventions.md):
//   * CV_32FC1 ("32FC1"): metres; NaN, ±inf, 0 and negative values are invalid;
//   * CV_16UC1 ("16UC1"): millimetres; 0 is invalid (d = 0.001·raw, as depth_image_proc).
// (depth_image_proc itself only rejects non-finite floats; 0 and negative float depths are treated
//  as invalid here because docs/conventions.md says so and because a point at the camera centre is
//  never a measurement.) Invalid pixels become NaN points; the cloud stays organised: point index
// v·width + u, width × height points, in row-major order like sensor_msgs/PointCloud2.
//
// Optionally the same pass applies a rigid transform (e.g. world_from_camera from tf), so the
// cloud comes out in the world frame at no extra sweep over memory.
//
// Cost: per-column (u − cx)/fx and per-row (v − cy)/fy factors are precomputed once per
// DepthToCloud, so a pixel costs one load, a validity test and 3 (6 with the transform)
// multiply-adds, and no heap allocation once the output is sized (test_perception counts them).
// 640 × 480 ≈ 0.25 ms per frame on one core, the same as a plain nested loop in depth_image_proc's
// style; ≈ 0.35 ms with the transform fused in (bench/bench_perception.cpp prints both).
//
// ROS-free on purpose (unit-tested without a master). PCL is only forward-declared here: include
// <pcl/point_cloud.h> and <pcl/point_types.h> where the PCL overloads are called.
#ifndef GRASPLDM_ROS_PERCEPTION_DEPTH_TO_CLOUD_H
#define GRASPLDM_ROS_PERCEPTION_DEPTH_TO_CLOUD_H

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspldm_ros/sim/pinhole_camera.h"

namespace pcl {
struct PointXYZ;
template <typename PointT>
class PointCloud;
}  // namespace pcl

namespace graspldm_ros::perception {

/// Intrinsics: the project's pinhole type (width, height, fx, fy, cx, cy; from CameraInfo:
/// width, height, K[0], K[4], K[2], K[5]). Only the struct is used; nothing from the sim library
/// is linked.
using CameraIntrinsics = sim::CameraIntrinsics;

/// Back-projects depth images of one camera. Construct once per camera (or whenever CameraInfo
/// changes), then call convert() every frame; it allocates nothing once the output has the right
/// size. Immutable after construction, so one instance may be shared between threads.
class DepthToCloud {
 public:
  /// Throws std::invalid_argument unless width, height > 0, fx, fy > 0 and all values finite.
  explicit DepthToCloud(const CameraIntrinsics& intrinsics);

  const CameraIntrinsics& intrinsics() const { return intrinsics_; }

  /// Organised cloud as a 3 × (width·height) matrix, column v·width + u; invalid pixels are NaN
  /// columns. If `target_from_camera` is given, points are mapped by it (e.g. world_from_camera,
  /// the inverse of a renderer's camera_from_world) in the same pass.
  /// `points` is resized only if its size differs. Returns the number of valid (finite) points.
  /// Throws std::invalid_argument unless `depth` is CV_32FC1 or CV_16UC1 of size width × height.
  std::size_t convert(const cv::Mat& depth, Eigen::Matrix3Xf& points,
                      const Eigen::Isometry3f* target_from_camera = nullptr) const;

  /// Same into a PCL cloud: width × height organised, is_dense = (no invalid pixel). The header
  /// (frame id, stamp) is left untouched. Returns the number of valid points.
  std::size_t convert(const cv::Mat& depth, pcl::PointCloud<pcl::PointXYZ>& cloud,
                      const Eigen::Isometry3f* target_from_camera = nullptr) const;

  /// Same into a caller-provided buffer of width·height points with `stride_floats` floats
  /// between consecutive points (3 for packed xyz, 4 for pcl::PointXYZ / PointCloud2 xyz+pad).
  /// The fourth float of a 4-stride layout is set to 1 (PCL's homogeneous coordinate; a whole
  /// 16-byte point is one store). Returns the number of valid points.
  std::size_t convert(const cv::Mat& depth, float* xyz, std::size_t stride_floats,
                      const Eigen::Isometry3f* target_from_camera = nullptr) const;

  /// The same pass fused with a crop: only the finite points inside the inclusive box
  /// [box_min, box_max] (target frame) are written, in pixel order, to `xyz1` (x, y, z, 1 per
  /// point; room for width·height points), their number to `inside`. The points are bit-identical
  /// to convert()'s; the organised cloud is never written. Returns the number of valid pixels.
  std::size_t convertInBox(const cv::Mat& depth, const Eigen::Isometry3f& target_from_camera,
                           const Eigen::Vector3f& box_min, const Eigen::Vector3f& box_max,
                           float* xyz1, std::size_t& inside) const;

 private:
  void checkDepth(const cv::Mat& depth) const;

  CameraIntrinsics intrinsics_;
  std::vector<float> column_factor_;  ///< (u − cx)/fx per column
  std::vector<float> row_factor_;     ///< (v − cy)/fy per row
};

/// One-shot convenience (builds the factor tables each call, ~2 µs for 640 × 480).
std::size_t depthToCloud(const cv::Mat& depth, const CameraIntrinsics& intrinsics,
                         Eigen::Matrix3Xf& points,
                         const Eigen::Isometry3f* target_from_camera = nullptr);
std::size_t depthToCloud(const cv::Mat& depth, const CameraIntrinsics& intrinsics,
                         pcl::PointCloud<pcl::PointXYZ>& cloud,
                         const Eigen::Isometry3f* target_from_camera = nullptr);

}  // namespace graspldm_ros::perception

#endif  // GRASPLDM_ROS_PERCEPTION_DEPTH_TO_CLOUD_H
