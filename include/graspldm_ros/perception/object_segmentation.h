// Table-top object segmentation of a point cloud in the world frame (docs/perception.md):
//   crop to the workspace box → voxel grid → table plane by RANSAC (normal ≈ expected axis) →
//   drop the table and a thin band above it → Euclidean clusters → one SegmentedObject per cluster.
//
// Built on PCL: RandomSampleConsensus with a SampleConsensusModelPerpendicularPlane whose
// distance loops run over a structure-of-arrays copy (pcl::SACSegmentation's steps and results,
// ≈ 10× faster than it) and ExtractIndices for the table removal. The crop is a single loop with
// pcl::CropBox's semantics (CropBox's per-call index arrays cost 10× more than the loop); the
// voxel grid gives pcl::VoxelGrid's voxels in its order from a stable radix sort instead of its
// sort (centroids summed in input order, so within float rounding of PCL's). DepthSegmenter
// (depth_segmenter.h) fuses the crop into the back-projection. Euclidean clustering defaults to
// a grid of cells of the cluster tolerance (euclideanClustersOnGrid below: the same clusters as
// pcl::EuclideanClusterExtraction, ≈ 5× faster here); PCL's octree or kd-tree versions stay
// selectable. PCL is only forward-declared here, and results are plain Eigen types. Scratch
// buffers of the voxel grid and the clustering stay with the calling thread between calls.
//
// Determinism: the same input and parameters give bit-identical results on every call. PCL's
// RANSAC draws samples from boost::mt19937 generators that the model seeds with a fixed
// 12345 (its `random` flag, which would seed from the clock, is never set); every call builds a
// fresh model, so no generator state carries over between calls, and RANSAC is run
// single-threaded. VoxelGrid and the clustering are deterministic algorithms.
//
// Object ids: objects are sorted by centroid x, then y (world frame), and numbered 0, 1, ... in
// that order (or by size, largest first, with ObjectOrder::kSize). For a static scene the x order
// is stable from frame to frame unless two objects' centroids lie within the noise in x; ids are
// not tracked across frames.
//
// ROS-free on purpose (unit-tested without a master).
#ifndef GRASPLDM_ROS_PERCEPTION_OBJECT_SEGMENTATION_H
#define GRASPLDM_ROS_PERCEPTION_OBJECT_SEGMENTATION_H

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace pcl {
struct PointXYZ;
template <typename PointT>
class PointCloud;
}  // namespace pcl

namespace graspldm_ros::perception {

/// How objects are ordered (and so numbered).
enum class ObjectOrder {
  kCentroidXY,  ///< increasing centroid x, ties by increasing y (default)
  kSize,        ///< most points first, ties by centroid x then y
};

/// How the Euclidean clusters are found (the same clusters every way, see the test).
enum class ClusterSearch {
  kGrid,    ///< euclideanClustersOnGrid (default): cells of side cluster_tolerance, union-find
  kOctree,  ///< pcl::EuclideanClusterExtraction on pcl::search::Octree, leaf = 2 × tolerance
  kKdTree,  ///< the same on pcl::search::KdTree (FLANN; a per-query OpenMP region costs ~5 µs here)
};

/// Parameters of segmentObjects(), flat (one scalar per ROS parameter). Lengths in metres, angles
/// in radians. Defaults fit the VGN / GIGA workspace (docs/simulation.md): a 0.30 m cube whose
/// lower corner (at table level, z = 0) is the world origin, seen from ~0.6 m.
struct SegmentationParams {
  // --- workspace crop box (world frame, inclusive). The box must contain part of the table for
  // the plane fit; z_min is 5 cm below the table so a table shifted by depth noise (dex noise's
  // gain of ±3 % moves a table 0.4 m below the camera by ±1.3 cm) stays inside.
  float crop_min_x = 0.0f;
  float crop_min_y = 0.0f;
  float crop_min_z = -0.05f;
  float crop_max_x = 0.30f;
  float crop_max_y = 0.30f;
  float crop_max_z = 0.30f;

  // --- voxel grid (centroid of the points in each voxel); <= 0 disables downsampling.
  float voxel_leaf = 0.003f;

  // --- table plane: RANSAC over the cropped, downsampled cloud for a plane whose normal lies
  // within table_angle_tolerance of (table_normal_x, y, z) (need not be unit length).
  float table_distance_threshold = 0.005f;  ///< RANSAC inlier distance
  int table_max_iterations = 1000;  ///< upper bound; RANSAC stops earlier at 99 % confidence
  float table_normal_x = 0.0f;
  float table_normal_y = 0.0f;
  float table_normal_z = 1.0f;
  float table_angle_tolerance = 0.1745329f;  ///< 10°
  int table_min_inliers = 500;               ///< fewer inliers → "no table found"
  /// The plane is accepted only if its height at the crop box centre (x, y) is within this
  /// distance of table_height (rejects a large flat object top when the table is not in view);
  /// <= 0 disables the check.
  float table_height_tolerance = 0.05f;
  /// Points with signed distance to the table plane below this (including everything under the
  /// table) are removed before clustering: the plane's inliers plus sensor noise on the table.
  /// Must be >= table_distance_threshold. The bottom `table_band` of every object is lost with it.
  float table_band = 0.01f;
  /// Expected table height (world z). Used for the plausibility check above and, if no table
  /// plane is found, as the fallback: only points with z > table_height + table_band are
  /// clustered (the message says so).
  float table_height = 0.0f;

  // --- Euclidean clustering of what is left (after downsampling, so sizes count voxels).
  float cluster_tolerance = 0.005f;
  int min_cluster_size = 50;
  int max_cluster_size = 100000;
  ClusterSearch cluster_search = ClusterSearch::kGrid;

  // --- output
  ObjectOrder order = ObjectOrder::kCentroidXY;
  bool compute_oriented_box = true;  ///< PCA box per object (cheap; off saves ~µs per object)

  // --- depth gain correction ("dex" noise multiplies the whole depth image by
  // α ≈ 1 ± 3 %, which scales every point about the camera centre C: p = C + α (p_true − C)).
  // When enabled and the table plane is found, α is estimated from the fitted plane as the ray
  // parameter t at which the camera's ray C + t (T − C) through T = (crop box centre x, y,
  // table_height) meets the plane (exact for a pure gain, also for a tilted fitted plane); all
  // input points are then rescaled about C by 1/α and the pipeline is run once more.
  // |α − 1| > max_depth_scale_error is rejected as implausible (message; the uncorrected result
  // is returned). SegmentationResult::depth_scale reports the α applied (1 if none).
  bool correct_depth_scale = false;
  float max_depth_scale_error = 0.1f;
  /// Camera centre C in the world frame (set per frame; only read if correct_depth_scale).
  float camera_x = 0.0f;
  float camera_y = 0.0f;
  float camera_z = 0.0f;

  Eigen::Vector3f cropMin() const { return {crop_min_x, crop_min_y, crop_min_z}; }
  Eigen::Vector3f cropMax() const { return {crop_max_x, crop_max_y, crop_max_z}; }
  Eigen::Vector3f tableNormal() const { return {table_normal_x, table_normal_y, table_normal_z}; }
  Eigen::Vector3f cameraOrigin() const { return {camera_x, camera_y, camera_z}; }
  void setCameraOrigin(const Eigen::Vector3f& c) {
    camera_x = c.x();
    camera_y = c.y();
    camera_z = c.z();
  }

  /// Throws std::invalid_argument naming the first parameter that is out of range: non-finite
  /// values, crop min > max, leaf > 0 but < 0.5 mm, threshold <= 0, iterations < 1, zero normal,
  /// angle not in (0, π/2], table_min_inliers < 3, band < threshold, cluster tolerance <= 0,
  /// min_cluster_size < 1, max < min, max_depth_scale_error not in (0, 1).
  void validate() const;
};

/// The table plane a·x + b·y + c·z + d = 0 in the world frame, (a, b, c) a unit normal pointing
/// to the same side as the expected normal (up), so a·x + b·y + c·z + d is the signed height of
/// a point above the table.
struct TablePlane {
  bool found = false;
  float a = 0.0f, b = 0.0f, c = 1.0f, d = 0.0f;
  std::size_t inlier_count =
      0;  ///< RANSAC inliers (voxels) of the accepted — or best rejected — plane

  Eigen::Vector3f normal() const { return {a, b, c}; }
  float signedDistance(const Eigen::Vector3f& p) const {
    return a * p.x() + b * p.y() + c * p.z() + d;
  }
  /// z of the plane above (x, y); NaN if the plane is vertical.
  float heightAt(float x, float y) const;
};

/// One object cluster.
struct SegmentedObject {
  int id = 0;               ///< index in SegmentationResult::objects (see ObjectOrder)
  Eigen::Matrix3Xf points;  ///< world frame, after cropping and voxel downsampling
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  ///< mean of `points`
  Eigen::Vector3f bbox_min = Eigen::Vector3f::Zero();  ///< axis-aligned bounds of `points`
  Eigen::Vector3f bbox_max = Eigen::Vector3f::Zero();
  /// Oriented box from PCA of `points` (if compute_oriented_box): world_from_box rotation
  /// (columns = box axes, largest extent first, right-handed), centre and half extents.
  Eigen::Matrix3f obb_rotation = Eigen::Matrix3f::Identity();
  Eigen::Vector3f obb_center = Eigen::Vector3f::Zero();
  Eigen::Vector3f obb_half_extents = Eigen::Vector3f::Zero();
};

/// Wall-clock milliseconds per stage (steady_clock).
struct SegmentationTimings {
  double crop_ms = 0.0;           ///< finite check + crop box
  double voxel_ms = 0.0;          ///< voxel grid
  double table_ms = 0.0;          ///< RANSAC plane fit
  double table_removal_ms = 0.0;  ///< band test + ExtractIndices
  double cluster_ms = 0.0;        ///< Euclidean clustering (grid, or search tree build + PCL)
  double objects_ms = 0.0;        ///< per-object points, centroid, boxes, sorting
  double total_ms = 0.0;          ///< the whole call, including copying the scene cloud out
};

struct SegmentationResult {
  Eigen::Matrix3Xf scene;  ///< cloud after crop + voxel grid (world frame)
  TablePlane table;
  std::vector<SegmentedObject> objects;
  SegmentationTimings timings;
  // Point counts along the pipeline.
  std::size_t input_points = 0;        ///< as given (organised clouds: width·height)
  std::size_t finite_points = 0;       ///< of which finite
  std::size_t cropped_points = 0;      ///< inside the crop box
  std::size_t above_table_points = 0;  ///< left for clustering
  /// Depth gain α estimated and undone (correct_depth_scale); 1 when not applied.
  float depth_scale = 1.0f;
  /// Empty when everything went as expected; otherwise human-readable notes joined by "; ":
  /// empty input, no finite points, nothing in the crop box, no table found (and the fallback
  /// used), voxel grid overflow, no objects found.
  std::string message;
};

/// Euclidean clustering: the connected components of the graph joining points at distance
/// <= `tolerance`, exactly pcl::EuclideanClusterExtraction's clusters (its octree search keeps
/// neighbours with squared distance <= tolerance², computed in float the same way). Two such
/// points lie in the same or in adjacent cells of a grid of side `tolerance`, so after sorting
/// the points by cell each occupied cell is compared with itself and its 13 forward neighbours
/// (one cursor per neighbouring row of cells walks the sorted cells), and joined pairs are merged
/// in a union-find. Clusters with fewer than `min_size` or more than `max_size` points are dropped.
/// Each cluster lists point indices in increasing order; clusters are ordered by their first
/// index. Returns false (and no clusters) if the cloud's extent exceeds 2^21 cells on an axis;
/// non-finite points must not be passed.
bool euclideanClustersOnGrid(const pcl::PointCloud<pcl::PointXYZ>& cloud, float tolerance,
                             int min_size, int max_size, std::vector<std::vector<int>>& clusters);

/// Runs the pipeline on a cloud in the world frame (organised or not; NaN points are skipped).
/// Never throws for bad data (empty / all-NaN clouds give an empty result and a message); throws
/// std::invalid_argument only for invalid params.
SegmentationResult segmentObjects(const pcl::PointCloud<pcl::PointXYZ>& cloud_in_world,
                                  const SegmentationParams& params = {});

/// Same for a 3 × N matrix (e.g. from DepthToCloud::convert; NaN columns are skipped). Copies
/// the finite points into a PCL cloud first (~0.3 ms for 640 × 480, counted in crop_ms).
SegmentationResult segmentObjects(const Eigen::Matrix3Xf& points_in_world,
                                  const SegmentationParams& params = {});

/// Every object's points in one 3 × N matrix (world frame), objects in their order.
Eigen::Matrix3Xf allObjectPoints(const SegmentationResult& result);

}  // namespace graspldm_ros::perception

#endif  // GRASPLDM_ROS_PERCEPTION_OBJECT_SEGMENTATION_H
