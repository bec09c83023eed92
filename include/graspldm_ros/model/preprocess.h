// Cloud and grasp pre-/post-processing shared by training and inference (torch-free).
//
// A cloud becomes a fixed-size, permutation-invariant input: non-finite points are dropped,
// farthest-point sampling (FPS) keeps `num_points` (starting at the point farthest from the mean,
// so the result does not depend on the input order), the kept points are centred on their mean
// and divided by `position_scale`. FPS order is kept, so the first `sa1_centroids` points are the
// level-1 centroids and the first `sa2_centroids` of those the level-2 centroids (an FPS prefix is
// itself an FPS). The kNN groups of both levels are computed here as index arrays; the encoder
// only gathers. Grasps are converted to / from the normalised grasp vector
// [TCP / position_scale, rotation (6D, or MRP / mrp_scale)] in the same centred frame.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "graspldm_ros/model/model_config.h"

namespace graspldm_ros::model {

struct PreparedCloud {
  Eigen::Matrix3Xf points;                           ///< num_points, centred and scaled, FPS order
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< mean of the kept points, input frame (m)
  std::vector<std::int64_t> sa1_groups;  ///< sa1_centroids × sa1_neighbours indices into points
  std::vector<std::int64_t> sa2_groups;  ///< sa2_centroids × sa2_neighbours indices into centroids
  int finite_points = 0;
};

/// Greedy FPS: `count` indices into `points` (all of them, in FPS order, when count ≥ size),
/// starting at `start`. O(count · size).
std::vector<int> farthestPointSampling(const Eigen::Matrix3Xf& points, int count, int start);

/// Indices of the k nearest of the first `num_candidates` columns of `points` for each of the
/// first `num_queries` columns (row-major, num_queries × k; a query is its own first neighbour).
/// When there are fewer candidates than k, the nearest ones repeat.
std::vector<std::int64_t> nearestNeighbours(const Eigen::Matrix3Xf& points, int num_queries,
                                            int num_candidates, int k);

/// The whole cloud pipeline. Throws ModelError when fewer than min_points finite points remain.
/// With fewer finite points than num_points the FPS order is repeated cyclically (duplicates
/// do not change a max pool).
PreparedCloud prepareCloud(const Eigen::Matrix3Xf& cloud, const ModelConfig& config);

/// Rotates a prepared cloud's points about the z axis (training augmentation; FPS and kNN are
/// invariant to it, so the index arrays stay valid).
void rotatePreparedCloudZ(PreparedCloud& cloud, double angle);

/// Grasp base pose in the cloud's input frame → normalised grasp vector (graspDim() values).
void graspToVector(const Eigen::Isometry3d& pose, const Eigen::Vector3d& centre,
                   const ModelConfig& config, float* out);
/// The same for the grasp turned 180° about its approach axis (the fingers swapped): a
/// parallel-jaw grasp and this one are the same grasp, so losses take the nearer of the two.
void flippedGraspToVector(const Eigen::Isometry3d& pose, const Eigen::Vector3d& centre,
                          const ModelConfig& config, float* out);
/// Network output (TCP, raw 6D or MRP) → base pose in the input frame; the rotation is always
/// orthonormal (Gram–Schmidt for 6D, a degenerate 6D falls back to the identity's axes).
Eigen::Isometry3d vectorToGrasp(const float* vector, const Eigen::Vector3d& centre,
                                const ModelConfig& config);

}  // namespace graspldm_ros::model
