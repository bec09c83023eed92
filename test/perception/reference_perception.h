// The perception core as it was before the single-pass rewrite (depth filter stages on whole
// images with OpenCV morphology and a full-image median, organised cloud → crop loop →
// pcl::VoxelGrid → RANSAC → ExtractIndices → grid clustering with binary searches), kept verbatim
// as the same-run baseline of bench/bench_perception.cpp and as the reference that
// test_perception compares the current pipeline with. Same parameter and result types as the
// library (perception/depth_filter.h, perception/object_segmentation.h); not installed.
#ifndef GRASPLDM_ROS_TEST_PERCEPTION_REFERENCE_PERCEPTION_H
#define GRASPLDM_ROS_TEST_PERCEPTION_REFERENCE_PERCEPTION_H

#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "graspldm_ros/perception/depth_filter.h"
#include "graspldm_ros/perception/object_segmentation.h"

namespace graspldm_ros::perception::reference {

/// The previous DepthFilter: every stage a whole-image pass (cv::medianBlur over all pixels even
/// when the noise gate then keeps the unfiltered depth, cv::erode / cv::dilate for the
/// flying-pixel test).
class DepthFilter {
 public:
  explicit DepthFilter(const DepthFilterParams& params = {});
  const DepthFilterParams& params() const { return params_; }
  const DepthFilterStats& stats() const { return stats_; }
  std::size_t apply(const cv::Mat& depth, cv::Mat& filtered);

 private:
  std::size_t toMetres(const cv::Mat& depth, cv::Mat& filtered);
  void medianStage(cv::Mat& filtered);
  void cutJumpEdges(cv::Mat& filtered);
  void fillHoles(cv::Mat& filtered);
  void smooth(cv::Mat& filtered);

  DepthFilterParams params_;
  DepthFilterStats stats_;
  cv::Mat metres_, zero_filled_, median_, low_, high_;
  cv::Mat kernel_, fill_kernel_;
  std::vector<float> residuals_;
};

/// The previous euclideanClustersOnGrid (cells found by binary search).
bool euclideanClustersOnGrid(const pcl::PointCloud<pcl::PointXYZ>& cloud, float tolerance,
                             int min_size, int max_size, std::vector<std::vector<int>>& clusters);

/// The previous segmentObjects (crop loop, pcl::VoxelGrid, ExtractIndices).
SegmentationResult segmentObjects(const pcl::PointCloud<pcl::PointXYZ>& cloud_in_world,
                                  const SegmentationParams& params = {});
SegmentationResult segmentObjects(const Eigen::Matrix3Xf& points_in_world,
                                  const SegmentationParams& params = {});

}  // namespace graspldm_ros::perception::reference

#endif  // GRASPLDM_ROS_TEST_PERCEPTION_REFERENCE_PERCEPTION_H
