// Depth image → objects for one camera, frame after frame (perception_node, bench_perception):
// the back-projection fused with the workspace crop (only the points inside the box are written,
// never the 640 × 480 organised cloud), then segmentObjects' stages on them. The result equals
// segmentObjects(the organised world cloud of DepthToCloud::convert, params) exactly
// (test_perception compares them); the buffer of cropped points is kept between frames.
//
// With correct_depth_scale the second pass rescales every finite point about the camera before
// cropping again, so that case converts the whole organised cloud (kept between frames too) and
// calls segmentObjects on it.
//
// ROS-free on purpose (unit-tested without a master). Not thread-safe (one per node / thread).
#ifndef GRASPLDM_ROS_PERCEPTION_DEPTH_SEGMENTER_H
#define GRASPLDM_ROS_PERCEPTION_DEPTH_SEGMENTER_H

#include <memory>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspldm_ros/perception/depth_to_cloud.h"
#include "graspldm_ros/perception/object_segmentation.h"

namespace graspldm_ros::perception {

class DepthSegmenter {
 public:
  /// Throws std::invalid_argument for unusable intrinsics (as DepthToCloud).
  explicit DepthSegmenter(const CameraIntrinsics& intrinsics);
  ~DepthSegmenter();
  DepthSegmenter(const DepthSegmenter&) = delete;
  DepthSegmenter& operator=(const DepthSegmenter&) = delete;

  const DepthToCloud& converter() const { return converter_; }

  /// Objects of `depth` (CV_32FC1 metres or CV_16UC1 millimetres, the camera's size) seen with
  /// world_from_camera. Throws std::invalid_argument for a wrong image type / size or invalid
  /// params; bad data gives an empty result and a message, as segmentObjects.
  /// SegmentationResult::finite_points is the number of valid pixels (0: nothing valid).
  SegmentationResult segment(const cv::Mat& depth, const Eigen::Isometry3f& world_from_camera,
                             const SegmentationParams& params);

 private:
  struct Buffers;
  DepthToCloud converter_;
  std::vector<float> inside_;  ///< x, y, z, 1 of the cropped points (width·height capacity)
  std::unique_ptr<Buffers> buffers_;
};

}  // namespace graspldm_ros::perception

#endif  // GRASPLDM_ROS_PERCEPTION_DEPTH_SEGMENTER_H
