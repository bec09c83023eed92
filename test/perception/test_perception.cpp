// Tests of the ROS-free perception core: depth → organised cloud (depth_image_proc semantics) and
// table-top object segmentation, on depth rendered by the simulated camera from GIGA's side view
// (docs/simulation.md) with known ground truth. No ROS master needed.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <string>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <pcl/filters/crop_box.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "../sim/test_meshes.h"
#include "allocation_counter.h"
#include "graspldm_ros/perception/depth_filter.h"
#include "graspldm_ros/perception/occlusion_shadow.h"
#include "graspldm_ros/perception/depth_to_cloud.h"
#include "graspldm_ros/perception/object_segmentation.h"
#include "graspldm_ros/sim/depth_noise.h"
#include "graspldm_ros/sim/depth_renderer.h"
#include "graspldm_ros/sim/pinhole_camera.h"

namespace gp = graspldm_ros::perception;
namespace gs = graspldm_ros::sim;

using graspldm_ros::testing::heapAllocations;

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

using graspldm_ros::sim::testing::pose;

/// Five objects resting on the table (z = 0) inside the 0.30 m workspace, ≥ 1.5 cm apart,
/// plus (optionally) the table as mesh id 0.
std::vector<gs::SceneMesh> tableScene(bool with_table = true) {
  namespace t = gs::testing;
  std::vector<gs::SceneMesh> s;
  if (with_table) s.push_back(gs::makePlane(0));
  s.push_back(t::sceneMesh(1, pose(0.07, 0.09, 0.035, 0.0), t::icosphere(0.035, 3)));  // sphere
  s.push_back(t::sceneMesh(2, pose(0.20, 0.08, 0.03, 0.5), t::box({0.04, 0.025, 0.03}, 8)));  // box
  s.push_back(t::sceneMesh(3, pose(0.15, 0.20, 0.05, 0.0),
                           t::cylinder(0.03, 0.10, 48, 10)));  // upright can
  s.push_back(
      t::sceneMesh(4, pose(0.245, 0.22, 0.02, -0.3), t::box({0.03, 0.03, 0.02}, 8)));  // flat box
  s.push_back(t::sceneMesh(5, pose(0.05, 0.225, 0.025, 0.2, M_PI / 2),
                           t::cylinder(0.025, 0.09, 48, 10)));  // lying can
  return s;
}

/// World-frame axis-aligned bounds of a mesh.
void meshBounds(const gs::SceneMesh& m, Eigen::Vector3f& lo, Eigen::Vector3f& hi) {
  const Eigen::Matrix3Xd w = m.world_from_mesh * m.vertices;
  lo = w.rowwise().minCoeff().cast<float>();
  hi = w.rowwise().maxCoeff().cast<float>();
}

/// A rendered frame of a scene from the GIGA side view, with its ground truth.
struct Frame {
  gs::CameraIntrinsics intrinsics;
  Eigen::Isometry3d camera_from_world;
  Eigen::Isometry3f world_from_camera;
  std::vector<gs::SceneMesh> scene;
  cv::Mat depth, mask;
};

Frame renderFrame(bool with_table = true) {
  Frame f;
  f.camera_from_world = gs::SphereViewpoint::gigaSideView().cameraFromWorld();
  f.world_from_camera = f.camera_from_world.inverse().cast<float>();
  f.scene = tableScene(with_table);
  gs::DepthRenderer renderer(f.intrinsics);
  renderer.render(f.scene, f.camera_from_world, f.depth, &f.mask);
  return f;
}

const Frame& tableFrame() {
  static const Frame frame = renderFrame(true);
  return frame;
}

/// Ground-truth visible points of each object id (back-projected from the instance mask with
/// the test's own double-precision formula), keeping world z >= min_z.
std::map<int, std::vector<Eigen::Vector3f>> visiblePoints(const Frame& f, float min_z) {
  std::map<int, std::vector<Eigen::Vector3f>> out;
  const Eigen::Isometry3d world_from_camera = f.camera_from_world.inverse();
  for (int v = 0; v < f.depth.rows; ++v) {
    for (int u = 0; u < f.depth.cols; ++u) {
      const int id = f.mask.at<std::int32_t>(v, u);
      const float d = f.depth.at<float>(v, u);
      if (id <= 0 || !std::isfinite(d)) continue;
      const Eigen::Vector3d p = world_from_camera * gs::backProject(f.intrinsics, u, v, d);
      if (p.z() >= min_z) out[id].push_back(p.cast<float>());
    }
  }
  return out;
}

Eigen::Vector3f mean(const std::vector<Eigen::Vector3f>& points) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const auto& p : points) s += p.cast<double>();
  return (s / static_cast<double>(points.size())).cast<float>();
}

/// Mean of the per-voxel means on the world-aligned grid of side `leaf` (the grid pcl::VoxelGrid
/// uses): the area-weighted centroid of a surface, which is what a voxelised cloud's mean
/// estimates, whereas the plain mean of pixels weights each surface patch by its projected area.
Eigen::Vector3f voxelMean(const std::vector<Eigen::Vector3f>& points, float leaf) {
  std::map<std::array<long, 3>, std::pair<Eigen::Vector3d, int>> voxels;
  for (const auto& p : points) {
    const std::array<long, 3> key = {static_cast<long>(std::floor(p.x() / leaf)),
                                     static_cast<long>(std::floor(p.y() / leaf)),
                                     static_cast<long>(std::floor(p.z() / leaf))};
    auto& [sum, count] = voxels.try_emplace(key, Eigen::Vector3d::Zero(), 0).first->second;
    sum += p.cast<double>();
    ++count;
  }
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const auto& [key, entry] : voxels) s += entry.first / entry.second;
  return (s / static_cast<double>(voxels.size())).cast<float>();
}

/// Every column of m lies in [lo, hi] (per coordinate).
bool columnsWithin(const Eigen::Matrix3Xf& m, const Eigen::Vector3f& lo,
                   const Eigen::Vector3f& hi) {
  for (Eigen::Index i = 0; i < m.cols(); ++i) {
    if (!((m.col(i).array() >= lo.array()).all() && (m.col(i).array() <= hi.array()).all()))
      return false;
  }
  return true;
}

bool overlaps(const Eigen::Vector3f& lo1, const Eigen::Vector3f& hi1, const Eigen::Vector3f& lo2,
              const Eigen::Vector3f& hi2) {
  return (lo1.array() <= hi2.array()).all() && (lo2.array() <= hi1.array()).all();
}

gp::SegmentationResult segmentFrame(const Frame& f, const cv::Mat& depth,
                                    const gp::SegmentationParams& params = {}) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  gp::DepthToCloud(f.intrinsics).convert(depth, cloud, &f.world_from_camera);
  return gp::segmentObjects(cloud, params);
}

// ---------------------------------------------------------------------------------------------
// depth → cloud
// ---------------------------------------------------------------------------------------------

TEST(DepthToCloud, FrontoParallelPlaneBackProjectsExactly) {
  // Synthetic constant depth: every point must equal (u − cx)·d/fx, (v − cy)·d/fy, d.
  gs::CameraIntrinsics k;
  const float d = 0.8f;
  cv::Mat depth(k.height, k.width, CV_32FC1, cv::Scalar(d));
  Eigen::Matrix3Xf points;
  const std::size_t valid = gp::DepthToCloud(k).convert(depth, points);
  ASSERT_EQ(valid, static_cast<std::size_t>(k.width * k.height));
  ASSERT_EQ(points.cols(), k.width * k.height);
  double worst = 0.0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3f p = points.col(v * k.width + u);
      const double x = (u - k.cx) * d / k.fx, y = (v - k.cy) * d / k.fy;
      EXPECT_EQ(p.z(), d);
      worst = std::max({worst, std::abs(p.x() - x), std::abs(p.y() - y)});
    }
  }
  EXPECT_LT(worst, 1e-7);  // float rounding of coordinates below 0.5 m

  // The same plane rendered by the simulated camera (camera frame = world): the cloud agrees
  // with sim::backProject of the rendered depth and lies on z = 0.8 to float rounding.
  std::vector<gs::SceneMesh> plane = {
      gs::makePlane(0, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.8)), 5.0)};
  gs::DepthRenderer renderer(k);
  cv::Mat rendered;
  renderer.render(plane, Eigen::Isometry3d::Identity(), rendered);
  gp::DepthToCloud(k).convert(rendered, points);
  worst = 0.0;
  for (int v = 0; v < k.height; v += 7) {
    for (int u = 0; u < k.width; u += 5) {
      const Eigen::Vector3f p = points.col(v * k.width + u);
      const Eigen::Vector3d expected = gs::backProject(k, u, v, rendered.at<float>(v, u));
      worst = std::max(worst, (p.cast<double>() - expected).cwiseAbs().maxCoeff());
      EXPECT_NEAR(p.z(), 0.8, 1e-6);
    }
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(DepthToCloud, NonSquarePixelsAndOffCentrePrincipalPoint) {
  gs::CameraIntrinsics k;
  k.width = 64;
  k.height = 48;
  k.fx = 61.5;
  k.fy = 58.25;
  k.cx = 30.7;
  k.cy = 25.1;
  cv::Mat depth(k.height, k.width, CV_32FC1);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
      depth.at<float>(v, u) = 0.3f + 0.01f * static_cast<float>(u + v);
  Eigen::Matrix3Xf points;
  gp::DepthToCloud(k).convert(depth, points);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d expected = gs::backProject(k, u, v, depth.at<float>(v, u));
      EXPECT_LT((points.col(v * k.width + u).cast<double>() - expected).norm(), 1e-6)
          << u << ", " << v;
    }
  }
}

TEST(DepthToCloud, InvalidPixelsBecomeNaNAndTheCloudStaysOrganised) {
  gs::CameraIntrinsics k;
  k.width = 8;
  k.height = 4;
  k.cx = 4;
  k.cy = 2;
  cv::Mat depth(k.height, k.width, CV_32FC1, cv::Scalar(1.0f));
  const std::vector<std::pair<int, float>> invalid = {
      {1, kNaN}, {5, 0.0f}, {9, -0.5f}, {17, kInf}, {30, -kInf}};
  for (const auto& [index, value] : invalid)
    depth.at<float>(index / k.width, index % k.width) = value;

  pcl::PointCloud<pcl::PointXYZ> cloud;
  const std::size_t valid = gp::DepthToCloud(k).convert(depth, cloud);
  EXPECT_EQ(valid, static_cast<std::size_t>(k.width * k.height) - invalid.size());
  EXPECT_EQ(cloud.width, 8u);
  EXPECT_EQ(cloud.height, 4u);
  EXPECT_EQ(cloud.size(), 32u);
  EXPECT_FALSE(cloud.is_dense);
  std::set<int> bad;
  for (const auto& entry : invalid) bad.insert(entry.first);
  for (int i = 0; i < 32; ++i) {
    const auto& p = cloud[static_cast<std::size_t>(i)];
    if (bad.count(i)) {
      EXPECT_TRUE(std::isnan(p.x) && std::isnan(p.y) && std::isnan(p.z)) << i;
    } else {
      EXPECT_EQ(p.z, 1.0f) << i;
      EXPECT_EQ(cloud.at(static_cast<std::size_t>(i % 8), static_cast<std::size_t>(i / 8)).x, p.x);
    }
  }

  // Same with the transform applied: NaN stays NaN, valid points move.
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
  t.translate(Eigen::Vector3f(1, 2, 3));
  gp::DepthToCloud(k).convert(depth, cloud, &t);
  for (int i = 0; i < 32; ++i) {
    EXPECT_EQ(std::isnan(cloud[static_cast<std::size_t>(i)].z), bad.count(i) == 1) << i;
  }

  // An all-valid image gives a dense cloud; the output is reused without reallocation.
  depth.setTo(cv::Scalar(2.0f));
  const auto* data = cloud.points.data();
  EXPECT_EQ(gp::DepthToCloud(k).convert(depth, cloud), 32u);
  EXPECT_TRUE(cloud.is_dense);
  EXPECT_EQ(cloud.points.data(), data);
}

TEST(DepthToCloud, Millimetre16UC1MatchesMetres32FC1) {
  gs::CameraIntrinsics k;
  cv::Mat mm(k.height, k.width, CV_16UC1);
  cv::Mat metres(k.height, k.width, CV_32FC1);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const std::uint16_t raw =
          ((u * 7 + v * 3) % 50 == 0) ? 0 : static_cast<std::uint16_t>(300 + (u * 13 + v) % 1700);
      mm.at<std::uint16_t>(v, u) = raw;
      metres.at<float>(v, u) = raw == 0 ? kNaN : 0.001f * raw;
    }
  }
  const gp::DepthToCloud converter(k);
  const Eigen::Isometry3f world_from_camera =
      gs::SphereViewpoint::gigaSideView().cameraFromWorld().inverse().cast<float>();
  for (const Eigen::Isometry3f* t :
       {static_cast<const Eigen::Isometry3f*>(nullptr), &world_from_camera}) {
    Eigen::Matrix3Xf a, b;
    const std::size_t valid_a = converter.convert(mm, a, t);
    const std::size_t valid_b = converter.convert(metres, b, t);
    EXPECT_EQ(valid_a, valid_b);
    EXPECT_LT(valid_a, static_cast<std::size_t>(k.width * k.height));
    for (Eigen::Index i = 0; i < a.cols(); ++i) {
      if (std::isnan(b(2, i))) {
        EXPECT_TRUE(a.col(i).array().isNaN().all()) << i;
      } else {
        EXPECT_EQ(a.col(i), b.col(i)) << i;  // same float arithmetic: bit-identical
      }
    }
  }
  // And against the formula for one pixel: 1234 mm at (100, 50).
  mm.at<std::uint16_t>(50, 100) = 1234;
  Eigen::Matrix3Xf a;
  converter.convert(mm, a);
  const Eigen::Vector3d expected = gs::backProject(k, 100, 50, 1.234);
  EXPECT_LT((a.col(50 * k.width + 100).cast<double>() - expected).norm(), 1e-6);
}

TEST(DepthToCloud, TransformInTheSamePassEqualsTransformAfterwards) {
  const Frame& f = tableFrame();
  const gp::DepthToCloud converter(f.intrinsics);
  Eigen::Matrix3Xf camera, world;
  const std::size_t valid_camera = converter.convert(f.depth, camera);
  const std::size_t valid_world = converter.convert(f.depth, world, &f.world_from_camera);
  EXPECT_EQ(valid_camera, valid_world);
  EXPECT_GT(valid_world, 250000u);  // the table fills most of the side view
  const Eigen::Isometry3d wc = f.camera_from_world.inverse();
  double worst = 0.0;
  for (Eigen::Index i = 0; i < camera.cols(); ++i) {
    if (std::isnan(camera(2, i))) {
      EXPECT_TRUE(world.col(i).array().isNaN().all());
      continue;
    }
    const Eigen::Vector3d expected = wc * camera.col(i).cast<double>();
    worst = std::max(worst, (world.col(i).cast<double>() - expected).norm());
  }
  EXPECT_LT(worst, 2e-6);

  // The table pixels land on z = 0 and the object pixels inside their meshes' bounds.
  for (int v = 0; v < f.depth.rows; v += 3) {
    for (int u = 0; u < f.depth.cols; u += 3) {
      const Eigen::Index i = v * f.depth.cols + u;
      const int id = f.mask.at<std::int32_t>(v, u);
      if (std::isnan(world(2, i))) continue;
      if (id == 0) {
        EXPECT_NEAR(world(2, i), 0.0, 1e-5);
      } else {
        Eigen::Vector3f lo, hi;
        meshBounds(f.scene[static_cast<std::size_t>(id)], lo, hi);
        EXPECT_TRUE(((world.col(i).array() >= lo.array() - 1e-4f) &&
                     (world.col(i).array() <= hi.array() + 1e-4f))
                        .all());
      }
    }
  }
}

TEST(DepthToCloud, AllocatesNothingPerFrame) {
  const Frame& f = tableFrame();
  const gp::DepthToCloud converter(f.intrinsics);
  Eigen::Matrix3Xf points;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  std::vector<float> buffer(static_cast<std::size_t>(f.intrinsics.width * f.intrinsics.height) * 4);
  converter.convert(f.depth, points, &f.world_from_camera);  // first call sizes the outputs
  converter.convert(f.depth, cloud, &f.world_from_camera);
  cv::Mat mm(f.depth.size(), CV_16UC1, cv::Scalar(500));
  const long before = heapAllocations();
  for (int i = 0; i < 5; ++i) {
    converter.convert(f.depth, points, &f.world_from_camera);
    converter.convert(f.depth, points);
    converter.convert(f.depth, cloud, &f.world_from_camera);
    converter.convert(mm, cloud);
    converter.convert(f.depth, buffer.data(), 4, &f.world_from_camera);
  }
  EXPECT_EQ(heapAllocations() - before, 0);
  // The counter does count: a resize allocates.
  Eigen::Matrix3Xf fresh;
  converter.convert(f.depth, fresh);
  EXPECT_GT(heapAllocations() - before, 0);
}

TEST(DepthToCloud, RejectsBadInputs) {
  gs::CameraIntrinsics k;
  const gp::DepthToCloud converter(k);
  Eigen::Matrix3Xf points;
  cv::Mat u8(k.height, k.width, CV_8UC1, cv::Scalar(1));
  EXPECT_THROW(converter.convert(u8, points), std::invalid_argument);
  cv::Mat small(10, 10, CV_32FC1, cv::Scalar(1.0f));
  EXPECT_THROW(converter.convert(small, points), std::invalid_argument);
  EXPECT_THROW(converter.convert(cv::Mat(), points), std::invalid_argument);
  cv::Mat ok(k.height, k.width, CV_32FC1, cv::Scalar(1.0f));
  std::vector<float> buffer(static_cast<std::size_t>(k.width * k.height) * 5);
  EXPECT_THROW(converter.convert(ok, buffer.data(), 5), std::invalid_argument);
  EXPECT_EQ(converter.convert(ok, buffer.data(), 4), static_cast<std::size_t>(k.width * k.height));
  gs::CameraIntrinsics bad = k;
  bad.fx = 0.0;
  EXPECT_THROW(gp::DepthToCloud{bad}, std::invalid_argument);
  bad = k;
  bad.width = 0;
  EXPECT_THROW(gp::DepthToCloud{bad}, std::invalid_argument);
  bad = k;
  bad.cy = std::nan("");
  EXPECT_THROW(gp::DepthToCloud{bad}, std::invalid_argument);
}

TEST(DepthToCloud, HandlesNonContinuousImages) {
  // A ROI view of a larger image (row stride ≠ width) converts like its copy.
  gs::CameraIntrinsics k;
  k.width = 100;
  k.height = 80;
  cv::Mat big(200, 300, CV_32FC1);
  cv::randu(big, 0.2f, 1.5f);
  const cv::Mat roi = big(cv::Rect(17, 33, 100, 80));
  ASSERT_FALSE(roi.isContinuous());
  Eigen::Matrix3Xf a, b;
  gp::DepthToCloud(k).convert(roi, a);
  gp::DepthToCloud(k).convert(roi.clone(), b);
  EXPECT_EQ(a, b);
}

// ---------------------------------------------------------------------------------------------
// segmentation
// ---------------------------------------------------------------------------------------------

TEST(ObjectSegmentation, FindsEveryObjectOnTheTableFromTheSideView) {
  const Frame& f = tableFrame();
  const gp::SegmentationParams params;
  const gp::SegmentationResult r = segmentFrame(f, f.depth, params);
  EXPECT_TRUE(r.message.empty()) << r.message;

  // Table: z = 0 with normal +z.
  ASSERT_TRUE(r.table.found);
  EXPECT_GT(r.table.c, 0.9999f);
  EXPECT_NEAR(r.table.d, 0.0f, 1e-3f);
  EXPECT_GT(r.table.inlier_count, 3000u);
  EXPECT_EQ(r.input_points, static_cast<std::size_t>(640 * 480));
  EXPECT_GT(r.scene.cols(), 3000);
  EXPECT_TRUE(columnsWithin(r.scene, params.cropMin(), params.cropMax()));

  // Objects: as many as placed; each matched to one ground-truth object by its visible surface.
  const auto visible =
      visiblePoints(f, params.table_band);  // the band above the table is removed by design
  ASSERT_EQ(visible.size(), 5u);
  ASSERT_EQ(r.objects.size(), visible.size());
  std::set<int> matched;
  for (std::size_t k = 0; k < r.objects.size(); ++k) {
    const gp::SegmentedObject& o = r.objects[k];
    EXPECT_EQ(o.id, static_cast<int>(k));
    if (k > 0) {
      EXPECT_LE(r.objects[k - 1].centroid.x(), o.centroid.x());  // documented order
    }
    int best = -1;
    float best_distance = kInf;
    for (const auto& [id, points] : visible) {
      const float distance = (mean(points) - o.centroid).norm();
      if (distance < best_distance) {
        best_distance = distance;
        best = id;
      }
    }
    EXPECT_LT(best_distance, 0.01f) << "object " << k << " nearest ground truth " << best;
    EXPECT_TRUE(matched.insert(best).second) << "two clusters matched object " << best;
    // The pixel mean above weights surfaces by projected area, the cluster's voxels by true area;
    // against the ground truth voxelised the same way the centroid is much tighter.
    const float voxel_distance =
        (voxelMean(visible.at(best), params.voxel_leaf) - o.centroid).norm();
    EXPECT_LT(voxel_distance, 0.003f) << "object " << k;
    Eigen::Vector3f lo, hi;
    meshBounds(f.scene[static_cast<std::size_t>(best)], lo, hi);
    EXPECT_TRUE(overlaps(o.bbox_min, o.bbox_max, lo, hi));
    // No table or neighbour points: the cluster lies inside the true box (voxel centroids and
    // float rounding allow a little slack).
    const float slack = 0.002f;
    EXPECT_TRUE((o.bbox_min.array() >= lo.array() - slack).all())
        << o.bbox_min.transpose() << " vs " << lo.transpose();
    EXPECT_TRUE((o.bbox_max.array() <= hi.array() + slack).all())
        << o.bbox_max.transpose() << " vs " << hi.transpose();
    EXPECT_GE(o.bbox_min.z(), params.table_band - 1e-4f);
    // Consistency of the descriptors.
    EXPECT_GE(o.points.cols(), params.min_cluster_size);
    EXPECT_TRUE(
        ((o.centroid.array() >= o.bbox_min.array()) && (o.centroid.array() <= o.bbox_max.array()))
            .all());
    EXPECT_NEAR(o.obb_rotation.determinant(), 1.0f, 1e-4f);
    EXPECT_TRUE((o.obb_rotation.transpose() * o.obb_rotation).isIdentity(1e-4f));
    EXPECT_GE(o.obb_half_extents.x(), o.obb_half_extents.y());
    EXPECT_GE(o.obb_half_extents.y(), o.obb_half_extents.z());
    const Eigen::Matrix3Xf local = o.obb_rotation.transpose() * (o.points.colwise() - o.obb_center);
    const Eigen::Vector3f margin = Eigen::Vector3f::Constant(1e-4f);
    EXPECT_TRUE(columnsWithin(local, -o.obb_half_extents - margin, o.obb_half_extents + margin));
    std::printf(
        "  object %zu: %ld voxels, centroid error %.2f mm (pixel mean), %.2f mm (voxel mean), "
        "ground truth id %d\n",
        k, static_cast<long>(o.points.cols()), best_distance * 1000.0f, voxel_distance * 1000.0f,
        best);
  }
  std::printf(
      "  stages (ms): crop %.2f voxel %.2f ransac %.2f removal %.2f cluster %.2f objects %.2f "
      "total %.2f\n",
      r.timings.crop_ms, r.timings.voxel_ms, r.timings.table_ms, r.timings.table_removal_ms,
      r.timings.cluster_ms, r.timings.objects_ms, r.timings.total_ms);
  EXPECT_GT(r.timings.total_ms, 0.0);
}

TEST(ObjectSegmentation, EigenAndPclEntryPointsAgree) {
  const Frame& f = tableFrame();
  Eigen::Matrix3Xf points;
  gp::DepthToCloud(f.intrinsics).convert(f.depth, points, &f.world_from_camera);
  const gp::SegmentationResult a = gp::segmentObjects(points);
  const gp::SegmentationResult b = segmentFrame(f, f.depth);
  ASSERT_EQ(a.objects.size(), b.objects.size());
  EXPECT_EQ(a.input_points, b.input_points);
  EXPECT_EQ(a.finite_points, b.finite_points);
  EXPECT_EQ(a.cropped_points, b.cropped_points);
  for (std::size_t k = 0; k < a.objects.size(); ++k) {
    EXPECT_EQ(a.objects[k].points.cols(), b.objects[k].points.cols());
    EXPECT_LT((a.objects[k].centroid - b.objects[k].centroid).norm(), 1e-5f);
  }
  // allObjectPoints: every object's points, objects in order.
  const Eigen::Matrix3Xf all = gp::allObjectPoints(a);
  Eigen::Index at = 0;
  for (const auto& o : a.objects) {
    ASSERT_LE(at + o.points.cols(), all.cols());
    EXPECT_TRUE(all.middleCols(at, o.points.cols()).isApprox(o.points));
    at += o.points.cols();
  }
  EXPECT_EQ(at, all.cols());
  EXPECT_EQ(gp::allObjectPoints(gp::SegmentationResult{}).cols(), 0);
}

TEST(ObjectSegmentation, CropMatchesPclCropBox) {
  const Frame& f = tableFrame();
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  gp::DepthToCloud(f.intrinsics).convert(f.depth, *cloud, &f.world_from_camera);
  gp::SegmentationParams params;
  params.voxel_leaf = 0.0f;  // scene = cropped cloud
  const gp::SegmentationResult r = gp::segmentObjects(*cloud, params);
  pcl::CropBox<pcl::PointXYZ> crop;
  crop.setInputCloud(cloud);
  crop.setMin(Eigen::Vector4f(params.crop_min_x, params.crop_min_y, params.crop_min_z, 1.0f));
  crop.setMax(Eigen::Vector4f(params.crop_max_x, params.crop_max_y, params.crop_max_z, 1.0f));
  pcl::PointCloud<pcl::PointXYZ> expected;
  crop.filter(expected);
  ASSERT_EQ(r.cropped_points, expected.size());
  ASSERT_EQ(static_cast<std::size_t>(r.scene.cols()), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(r.scene.col(static_cast<Eigen::Index>(i)), expected[i].getVector3fMap()) << i;
  }
}

TEST(ObjectSegmentation, OctreeAndKdTreeSearchGiveTheSameClusters) {
  const Frame& f = tableFrame();
  gs::DepthNoise noise("dex", 3);
  const cv::Mat noisy = noise.noisy(f.depth);
  gp::SegmentationParams params;
  params.cluster_search = gp::ClusterSearch::kOctree;
  const gp::SegmentationResult octree = segmentFrame(f, noisy, params);
  params.cluster_search = gp::ClusterSearch::kKdTree;
  const gp::SegmentationResult kdtree = segmentFrame(f, noisy, params);
  ASSERT_EQ(octree.objects.size(), kdtree.objects.size());
  for (std::size_t k = 0; k < octree.objects.size(); ++k) {
    EXPECT_EQ(octree.objects[k].points, kdtree.objects[k].points) << k;
  }
}

/// Same objects, point for point (the PCL clusters list indices in increasing order too, and
/// objects are sorted by centroid afterwards).
void expectSameObjects(const gp::SegmentationResult& a, const gp::SegmentationResult& b,
                       const std::string& what) {
  ASSERT_EQ(a.objects.size(), b.objects.size()) << what;
  for (std::size_t k = 0; k < a.objects.size(); ++k) {
    EXPECT_EQ(a.objects[k].points, b.objects[k].points) << what << ", object " << k;
  }
}

TEST(ObjectSegmentation, GridClusteringEqualsPclEuclideanClustering) {
  const Frame& f = tableFrame();
  const Frame no_table = renderFrame(/*with_table=*/false);
  struct Case {
    std::string name;
    const Frame* frame;
    cv::Mat depth;
    gp::SegmentationParams params;
  };
  std::vector<Case> cases;
  cases.push_back({"clean", &f, f.depth, {}});
  for (std::uint64_t seed : {2, 5}) {
    gs::DepthNoise noise("dex", seed);
    cases.push_back({"dex " + std::to_string(seed), &f, noise.noisy(f.depth), {}});
  }
  {
    gs::DepthNoise noise("depth", 4);  // per-pixel noise: ragged clusters and stray points
    Case c{"depth noise, tolerance 6 mm, min 5", &f, noise.noisy(f.depth), {}};
    c.params.cluster_tolerance = 0.006f;
    c.params.min_cluster_size = 5;
    cases.push_back(c);
  }
  {
    Case c{"no voxel grid", &f, f.depth, {}};
    c.params.voxel_leaf = 0.0f;
    c.params.min_cluster_size = 300;
    c.params.max_cluster_size = 1000000;
    c.params.table_min_inliers = 5000;
    cases.push_back(c);
  }
  {
    Case c{"tolerance 3 cm merges neighbours", &f, f.depth, {}};
    c.params.cluster_tolerance = 0.03f;
    cases.push_back(c);
  }
  {
    // Between the smallest and the largest object's size: some objects go, some stay.
    const gp::SegmentationResult clean = segmentFrame(f, f.depth);
    Eigen::Index smallest = std::numeric_limits<Eigen::Index>::max(), largest = 0;
    for (const auto& o : clean.objects) {
      smallest = std::min(smallest, o.points.cols());
      largest = std::max(largest, o.points.cols());
    }
    Case c{"max_cluster_size drops the big ones", &f, f.depth, {}};
    c.params.max_cluster_size = static_cast<int>((smallest + largest) / 2);
    cases.push_back(c);
  }
  cases.push_back({"no table", &no_table, no_table.depth, {}});
  for (Case& c : cases) {
    c.params.cluster_search = gp::ClusterSearch::kGrid;
    const gp::SegmentationResult grid = segmentFrame(*c.frame, c.depth, c.params);
    c.params.cluster_search = gp::ClusterSearch::kOctree;
    const gp::SegmentationResult octree = segmentFrame(*c.frame, c.depth, c.params);
    EXPECT_FALSE(octree.objects.empty()) << c.name;
    if (c.name.rfind("max_cluster_size", 0) == 0) {
      EXPECT_LT(octree.objects.size(), 5u);
    }
    expectSameObjects(grid, octree, c.name);
    std::printf("  %-40s %zu objects, cluster ms: grid %.3f, PCL octree %.3f\n", c.name.c_str(),
                grid.objects.size(), grid.timings.cluster_ms, octree.timings.cluster_ms);
  }
}

TEST(ObjectSegmentation, GridClusteringJoinsExactlyWithinTheTolerance) {
  // A chain along a cell diagonal, steps just inside and just outside the tolerance.
  const float tolerance = 0.01f;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  const Eigen::Vector3f dir = Eigen::Vector3f(1, 1, 1).normalized();
  Eigen::Vector3f p(0.003f, 0.007f, -0.002f);
  auto add = [&](float step) {
    p += step * dir;
    cloud.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  };
  cloud.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  for (int i = 0; i < 4; ++i) add(0.0099f);  // one cluster of 5
  add(0.0102f);                              // gap: new cluster
  for (int i = 0; i < 2; ++i) add(0.0098f);  // cluster of 3
  add(0.05f);                                // a single point
  std::vector<std::vector<int>> clusters;
  ASSERT_TRUE(gp::euclideanClustersOnGrid(cloud, tolerance, 1, 100, clusters));
  ASSERT_EQ(clusters.size(), 3u);
  EXPECT_EQ(clusters[0], (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(clusters[1], (std::vector<int>{5, 6, 7}));
  EXPECT_EQ(clusters[2], (std::vector<int>{8}));
  ASSERT_TRUE(gp::euclideanClustersOnGrid(cloud, tolerance, 2, 4, clusters));
  ASSERT_EQ(clusters.size(), 1u);  // the 5 and the single point are outside [2, 4]
  EXPECT_EQ(clusters[0], (std::vector<int>{5, 6, 7}));
  // Negative coordinates and an extent of many cells are fine; an absurd extent is refused.
  pcl::PointCloud<pcl::PointXYZ> far;
  far.push_back(pcl::PointXYZ(-3.0f, 0.0f, 0.0f));
  far.push_back(pcl::PointXYZ(-3.0f, 0.005f, 0.0f));
  far.push_back(pcl::PointXYZ(4.0f, 0.0f, 0.0f));
  ASSERT_TRUE(gp::euclideanClustersOnGrid(far, tolerance, 1, 100, clusters));
  EXPECT_EQ(clusters.size(), 2u);
  far.push_back(pcl::PointXYZ(1e5f, 0.0f, 0.0f));
  EXPECT_FALSE(gp::euclideanClustersOnGrid(far, tolerance, 1, 100, clusters));
  EXPECT_TRUE(clusters.empty());
}

TEST(ObjectSegmentation, IsDeterministic) {
  const Frame& f = tableFrame();
  // Dex noise makes RANSAC's job non-trivial (no exactly planar table), so sampling matters.
  gs::DepthNoise noise("dex", 7);
  const cv::Mat noisy = noise.noisy(f.depth);
  const gp::SegmentationResult a = segmentFrame(f, noisy);
  const gp::SegmentationResult b = segmentFrame(f, noisy);
  segmentFrame(f, f.depth);  // another frame in between: no state may carry over
  const gp::SegmentationResult c = segmentFrame(f, noisy.clone());
  for (const gp::SegmentationResult* other : {&b, &c}) {
    EXPECT_EQ(a.table.found, other->table.found);
    EXPECT_EQ(a.table.a, other->table.a);
    EXPECT_EQ(a.table.b, other->table.b);
    EXPECT_EQ(a.table.c, other->table.c);
    EXPECT_EQ(a.table.d, other->table.d);
    EXPECT_EQ(a.table.inlier_count, other->table.inlier_count);
    EXPECT_EQ(a.scene, other->scene);
    ASSERT_EQ(a.objects.size(), other->objects.size());
    for (std::size_t k = 0; k < a.objects.size(); ++k) {
      EXPECT_EQ(a.objects[k].points, other->objects[k].points);
      EXPECT_EQ(a.objects[k].centroid, other->objects[k].centroid);
      EXPECT_EQ(a.objects[k].obb_rotation, other->objects[k].obb_rotation);
    }
    EXPECT_EQ(a.message, other->message);
  }
}

TEST(ObjectSegmentation, DexNoiseStillGivesTheRightObjectCount) {
  const Frame& f = tableFrame();
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    gs::DepthNoise noise("dex", seed);
    const gp::SegmentationResult r = segmentFrame(f, noise.noisy(f.depth));
    EXPECT_TRUE(r.table.found) << "seed " << seed << ": " << r.message;
    EXPECT_EQ(r.objects.size(), 5u) << "seed " << seed << ": " << r.message;
  }
}

TEST(ObjectSegmentation, Millimetre16UC1DepthGivesTheSameObjects) {
  const Frame& f = tableFrame();
  cv::Mat mm(f.depth.size(), CV_16UC1);
  for (int v = 0; v < f.depth.rows; ++v) {
    for (int u = 0; u < f.depth.cols; ++u) {
      const float d = f.depth.at<float>(v, u);
      mm.at<std::uint16_t>(v, u) =
          std::isfinite(d) ? static_cast<std::uint16_t>(std::lround(d * 1000.0f)) : 0;
    }
  }
  const gp::SegmentationResult metres = segmentFrame(f, f.depth);
  const gp::SegmentationResult millimetres = segmentFrame(f, mm);
  EXPECT_TRUE(millimetres.table.found) << millimetres.message;
  ASSERT_EQ(millimetres.objects.size(), metres.objects.size());
  for (std::size_t k = 0; k < metres.objects.size(); ++k) {
    EXPECT_LT((millimetres.objects[k].centroid - metres.objects[k].centroid).norm(), 2e-3f) << k;
  }
}

TEST(ObjectSegmentation, EmptyAndAllNaNInputsGiveAMessageNotACrash) {
  pcl::PointCloud<pcl::PointXYZ> empty;
  gp::SegmentationResult r = gp::segmentObjects(empty);
  EXPECT_TRUE(r.objects.empty());
  EXPECT_FALSE(r.table.found);
  EXPECT_NE(r.message.find("empty"), std::string::npos) << r.message;

  r = gp::segmentObjects(Eigen::Matrix3Xf(3, 0));
  EXPECT_NE(r.message.find("empty"), std::string::npos) << r.message;

  // A depth image with no valid pixel (a camera seeing nothing) → all-NaN organised cloud.
  gs::CameraIntrinsics k;
  cv::Mat nan_depth(k.height, k.width, CV_32FC1, cv::Scalar(kNaN));
  pcl::PointCloud<pcl::PointXYZ> cloud;
  EXPECT_EQ(gp::DepthToCloud(k).convert(nan_depth, cloud), 0u);
  r = gp::segmentObjects(cloud);
  EXPECT_TRUE(r.objects.empty());
  EXPECT_EQ(r.input_points, static_cast<std::size_t>(k.width * k.height));
  EXPECT_EQ(r.finite_points, 0u);
  EXPECT_NE(r.message.find("no finite points"), std::string::npos) << r.message;

  Eigen::Matrix3Xf nan_points;
  cv::Mat zero_depth(k.height, k.width, CV_16UC1, cv::Scalar(0));
  gp::DepthToCloud(k).convert(zero_depth, nan_points);
  r = gp::segmentObjects(nan_points);
  EXPECT_TRUE(r.objects.empty());
  EXPECT_NE(r.message.find("no finite points"), std::string::npos) << r.message;

  // A cloud that claims to be dense but holds NaNs is handled too.
  cloud.is_dense = true;
  cloud[0] = pcl::PointXYZ(0.1f, 0.1f, 0.1f);
  r = gp::segmentObjects(cloud);
  EXPECT_TRUE(r.objects.empty());
  EXPECT_EQ(r.cropped_points, 1u);
  EXPECT_NE(r.message.find("no table found"), std::string::npos) << r.message;
}

TEST(ObjectSegmentation, CloudOutsideTheCropBoxSaysSo) {
  const Frame& f = tableFrame();
  // Forgetting the camera → world transform leaves the cloud in the optical frame (z ≈ 0.3–1 m
  // forward, mostly outside the workspace box).
  pcl::PointCloud<pcl::PointXYZ> cloud;
  gp::DepthToCloud(f.intrinsics).convert(f.depth, cloud);
  gp::SegmentationParams params;
  params.crop_min_x = 5.0f;  // a box nowhere near the cloud
  params.crop_max_x = 6.0f;
  const gp::SegmentationResult r = gp::segmentObjects(cloud, params);
  EXPECT_TRUE(r.objects.empty());
  EXPECT_EQ(r.cropped_points, 0u);
  EXPECT_NE(r.message.find("crop box"), std::string::npos) << r.message;
}

TEST(ObjectSegmentation, WithoutATableFallsBackToTheTableHeight) {
  // Objects floating in front of an empty background: no plane to find.
  const Frame f = renderFrame(/*with_table=*/false);
  const gp::SegmentationResult r = segmentFrame(f, f.depth);
  EXPECT_FALSE(r.table.found);
  EXPECT_NE(r.message.find("no table found"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("table_height + table_band"), std::string::npos) << r.message;
  EXPECT_EQ(r.objects.size(), 5u) << r.message;
  for (const auto& o : r.objects) EXPECT_GT(o.bbox_min.z(), 0.01f);
}

TEST(ObjectSegmentation, EmptyTableReportsNoObjects) {
  gs::CameraIntrinsics k;
  std::vector<gs::SceneMesh> table = {gs::makePlane(0)};
  const Eigen::Isometry3d camera_from_world = gs::SphereViewpoint::gigaSideView().cameraFromWorld();
  gs::DepthRenderer renderer(k);
  cv::Mat depth;
  renderer.render(table, camera_from_world, depth);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  const Eigen::Isometry3f world_from_camera = camera_from_world.inverse().cast<float>();
  gp::DepthToCloud(k).convert(depth, cloud, &world_from_camera);
  const gp::SegmentationResult r = gp::segmentObjects(cloud);
  EXPECT_TRUE(r.table.found);
  EXPECT_TRUE(r.objects.empty());
  EXPECT_EQ(r.above_table_points, 0u);
  EXPECT_NE(r.message.find("no objects found"), std::string::npos) << r.message;
}

TEST(ObjectSegmentation, SizeOrderAndNoVoxelGrid) {
  const Frame& f = tableFrame();
  gp::SegmentationParams params;
  params.order = gp::ObjectOrder::kSize;
  params.voxel_leaf = 0.0f;  // full resolution: sizes count pixels
  params.min_cluster_size = 300;
  params.max_cluster_size = 1000000;
  params.table_min_inliers = 5000;
  const gp::SegmentationResult r = segmentFrame(f, f.depth, params);
  EXPECT_TRUE(r.table.found) << r.message;
  ASSERT_EQ(r.objects.size(), 5u) << r.message;
  for (std::size_t k = 1; k < r.objects.size(); ++k) {
    EXPECT_GE(r.objects[k - 1].points.cols(), r.objects[k].points.cols());
  }
  EXPECT_EQ(static_cast<std::size_t>(r.scene.cols()), r.cropped_points);
}

TEST(ObjectSegmentation, RejectsInvalidParams) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  auto expectThrow = [&](auto change) {
    gp::SegmentationParams p;
    change(p);
    EXPECT_THROW(gp::segmentObjects(cloud, p), std::invalid_argument);
  };
  expectThrow([](gp::SegmentationParams& p) { p.crop_min_x = 1.0f; });
  expectThrow([](gp::SegmentationParams& p) { p.crop_max_z = kNaN; });
  expectThrow([](gp::SegmentationParams& p) { p.voxel_leaf = 1e-5f; });
  expectThrow([](gp::SegmentationParams& p) { p.table_distance_threshold = 0.0f; });
  expectThrow([](gp::SegmentationParams& p) { p.table_max_iterations = 0; });
  expectThrow([](gp::SegmentationParams& p) {
    p.table_normal_x = p.table_normal_y = p.table_normal_z = 0.0f;
  });
  expectThrow([](gp::SegmentationParams& p) { p.table_angle_tolerance = 0.0f; });
  expectThrow([](gp::SegmentationParams& p) { p.table_band = 0.001f; });
  expectThrow([](gp::SegmentationParams& p) { p.cluster_tolerance = -1.0f; });
  expectThrow([](gp::SegmentationParams& p) { p.min_cluster_size = 0; });
  expectThrow([](gp::SegmentationParams& p) { p.max_cluster_size = 10; });
  EXPECT_NO_THROW(gp::SegmentationParams{}.validate());
}

TEST(ObjectSegmentation, CorrectsADepthGainFromTheTablePlane) {
  // A depth gain α scales every point about the camera centre; the table plane reveals α.
  const Frame& f = tableFrame();
  const Eigen::Vector3f camera = f.world_from_camera.translation();
  const gp::SegmentationResult clean = segmentFrame(f, f.depth);
  ASSERT_TRUE(clean.table.found);
  ASSERT_EQ(clean.objects.size(), 5u) << clean.message;
  EXPECT_FLOAT_EQ(clean.depth_scale, 1.0f);
  gp::SegmentationParams corrected;
  corrected.correct_depth_scale = true;
  corrected.setCameraOrigin(camera);
  for (const float gain : {1.03f, 0.97f}) {
    SCOPED_TRACE("gain " + std::to_string(gain));
    const cv::Mat depth = f.depth * gain;
    const gp::SegmentationResult plain = segmentFrame(f, depth);
    const gp::SegmentationResult fixed = segmentFrame(f, depth, corrected);
    EXPECT_FLOAT_EQ(plain.depth_scale, 1.0f);
    EXPECT_NEAR(fixed.depth_scale, gain, 0.002f) << fixed.message;
    ASSERT_TRUE(fixed.table.found) << fixed.message;
    EXPECT_NEAR(fixed.table.heightAt(0.15f, 0.15f), 0.0f, 1e-3f);
    ASSERT_EQ(plain.objects.size(), clean.objects.size()) << plain.message;
    ASSERT_EQ(fixed.objects.size(), clean.objects.size()) << fixed.message;
    for (std::size_t k = 0; k < clean.objects.size(); ++k) {
      const float err_fixed = (fixed.objects[k].centroid - clean.objects[k].centroid).norm();
      const float err_plain = (plain.objects[k].centroid - clean.objects[k].centroid).norm();
      EXPECT_LT(err_fixed, 0.002f) << "object " << k;
      EXPECT_GE(err_plain, 0.005f) << "object " << k;
    }
  }
  // A wrong camera origin gives an implausible gain: rejected, uncorrected result.
  gp::SegmentationParams wrong = corrected;
  wrong.setCameraOrigin(Eigen::Vector3f(0.15f, 0.15f, 0.05f));
  const gp::SegmentationResult rejected = segmentFrame(f, f.depth * 1.03f, wrong);
  EXPECT_FLOAT_EQ(rejected.depth_scale, 1.0f);
  EXPECT_NE(rejected.message.find("implausible"), std::string::npos) << rejected.message;
  EXPECT_THROW(
      [&] {
        gp::SegmentationParams p;
        p.max_depth_scale_error = 0.0f;
        p.validate();
      }(),
      std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// depth pre-filter (median + flying-pixel test)
// ---------------------------------------------------------------------------------------------

/// The filter configuration config/tools/declutter.yaml uses (median 5, jump-edge 0.02, r = 1).
gp::DepthFilterParams declutterFilter() {
  gp::DepthFilterParams p;
  p.median_kernel = 5;
  p.jump_edge_threshold = 0.02f;
  p.jump_edge_radius = 1;
  return p;
}

/// The same with the wider window r = 2 (removes more: ramps of blur, grazing faces).
gp::DepthFilterParams wideFilter() {
  gp::DepthFilterParams p = declutterFilter();
  p.jump_edge_radius = 2;
  return p;
}

/// RMS of (|p − centre| − radius) over the sphere's (object 1) pixels that are valid in `depth`,
/// back-projected to the world; also their count.
double sphereSurfaceRms(const Frame& f, const cv::Mat& depth, std::size_t* count = nullptr) {
  const Eigen::Vector3d centre(0.07, 0.09, 0.035);
  const double radius = 0.035;
  const Eigen::Isometry3d world_from_camera = f.camera_from_world.inverse();
  double sum = 0.0;
  std::size_t n = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const float d = depth.at<float>(v, u);
      if (f.mask.at<std::int32_t>(v, u) != 1 || !(d > 0.0f) || !std::isfinite(d)) continue;
      const Eigen::Vector3d p = world_from_camera * gs::backProject(f.intrinsics, u, v, d);
      const double e = (p - centre).norm() - radius;
      sum += e * e;
      ++n;
    }
  }
  if (count != nullptr) *count = n;
  return n > 0 ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}

/// Fraction of the points of `r`'s object clusters more than 5 mm from every visible ground-truth
/// object point of the frame (points in free space, table speckle, fuzz).
double farFraction(const Frame& f, const gp::SegmentationResult& r) {
  auto truth = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& [id, pts] : visiblePoints(f, 0.0f))
    for (const auto& t : pts) truth->push_back(pcl::PointXYZ(t.x(), t.y(), t.z()));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(truth);
  std::vector<int> index(1);
  std::vector<float> d2(1);
  std::size_t n = 0, far = 0;
  for (const auto& o : r.objects)
    for (Eigen::Index i = 0; i < o.points.cols(); ++i) {
      tree.nearestKSearch(pcl::PointXYZ(o.points(0, i), o.points(1, i), o.points(2, i)), 1, index,
                          d2);
      far += d2[0] > 25e-6f ? 1 : 0;
      ++n;
    }
  return n > 0 ? static_cast<double>(far) / static_cast<double>(n) : 0.0;
}

TEST(DepthFilter, OffIsTheIdentityInMetres) {
  const Frame& f = tableFrame();
  gp::DepthFilter off;
  EXPECT_FALSE(off.params().enabled());
  cv::Mat depth = f.depth.clone();
  depth.at<float>(10, 10) = 0.0f;
  depth.at<float>(10, 11) = -1.0f;
  depth.at<float>(10, 12) = kInf;
  cv::Mat out;
  const std::size_t valid = off.apply(depth, out);
  ASSERT_EQ(out.type(), CV_32FC1);
  std::size_t expected_valid = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const float d = depth.at<float>(v, u);
      const bool ok = d > 0.0f && std::isfinite(d);
      expected_valid += ok ? 1 : 0;
      if (ok) {
        ASSERT_EQ(out.at<float>(v, u), d) << u << ", " << v;
      } else {
        ASSERT_TRUE(std::isnan(out.at<float>(v, u))) << u << ", " << v;
      }
    }
  }
  EXPECT_EQ(valid, expected_valid);
  EXPECT_EQ(off.stats().jump_edge_invalid, 0u);
  // 16UC1 millimetres come out in metres, 0 as NaN.
  cv::Mat mm(2, 2, CV_16UC1);
  mm.at<std::uint16_t>(0, 0) = 600;
  mm.at<std::uint16_t>(0, 1) = 0;
  mm.at<std::uint16_t>(1, 0) = 1234;
  mm.at<std::uint16_t>(1, 1) = 65535;
  EXPECT_EQ(off.apply(mm, out), 3u);
  EXPECT_FLOAT_EQ(out.at<float>(0, 0), 0.6f);
  EXPECT_TRUE(std::isnan(out.at<float>(0, 1)));
  EXPECT_FLOAT_EQ(out.at<float>(1, 0), 1.234f);
}

TEST(DepthFilter, CleanDepthIsUnchangedWithinTolerance) {
  // Rendered clean depth: the pixels the filter keeps keep their depth (a median of a smooth
  // surface is the surface); what it removes is a rim along depth steps and surfaces seen at
  // grazing angles (steeper than ≈ 20° for r = 2, ≈ 10° for r = 1).
  const Frame& f = tableFrame();
  for (const gp::DepthFilterParams& params : {declutterFilter(), wideFilter()}) {
    SCOPED_TRACE("jump_edge_radius " + std::to_string(params.jump_edge_radius));
    gp::DepthFilter filter(params);
    cv::Mat out;
    filter.apply(f.depth, out);
    std::map<int, std::pair<std::size_t, std::size_t>> per_object;  // id -> (pixels, kept)
    std::size_t object_pixels = 0, kept = 0, off_by_1mm = 0;
    double max_error = 0.0;
    for (int v = 0; v < out.rows; ++v) {
      for (int u = 0; u < out.cols; ++u) {
        const float d = out.at<float>(v, u);
        const float clean = f.depth.at<float>(v, u);
        if (std::isnan(clean)) {
          ASSERT_TRUE(std::isnan(d)) << "an invalid pixel became valid at " << u << ", " << v;
          continue;
        }
        const int id = f.mask.at<std::int32_t>(v, u);
        if (id <= 0) continue;
        ++object_pixels;
        ++per_object[id].first;
        if (std::isnan(d)) continue;
        ++kept;
        ++per_object[id].second;
        const double e = std::abs(static_cast<double>(d) - clean);
        max_error = std::max(max_error, e);
        off_by_1mm += e > 0.001 ? 1 : 0;
      }
    }
    ASSERT_GT(object_pixels, 10000u);
    const double keep_min = params.jump_edge_radius == 1 ? 0.85 : 0.55;
    for (const auto& [id, counts] : per_object) {
      EXPECT_GT(static_cast<double>(counts.second), keep_min * static_cast<double>(counts.first))
          << "object " << id;
    }
    EXPECT_GT(static_cast<double>(kept),
              (params.jump_edge_radius == 1 ? 0.9 : 0.75) * static_cast<double>(object_pixels));
    EXPECT_LT(static_cast<double>(off_by_1mm), 0.03 * static_cast<double>(kept));
    EXPECT_LT(max_error, 0.01);  // never a step's worth
    EXPECT_NEAR(sphereSurfaceRms(f, out), sphereSurfaceRms(f, f.depth), 2e-4);

    // The pipeline still finds all five objects, near their unfiltered centroids (closer with
    // r = 1, which removes less of the silhouettes).
    const gp::SegmentationResult plain = segmentFrame(f, f.depth);
    const gp::SegmentationResult filtered = segmentFrame(f, out);
    ASSERT_EQ(plain.objects.size(), 5u) << plain.message;
    ASSERT_EQ(filtered.objects.size(), 5u) << filtered.message;
    const float shift_max = params.jump_edge_radius == 1 ? 0.004f : 0.015f;
    for (std::size_t k = 0; k < 5; ++k) {
      EXPECT_LT((filtered.objects[k].centroid - plain.objects[k].centroid).norm(), shift_max)
          << "object " << k;
    }
  }
}

TEST(DepthFilter, MedianShrinksPerPixelNoiseOnASphere) {
  // The "depth" noise model, N(0, 1 cm) per pixel, on the rendered sphere: the filtered
  // surface error is a fraction of the unfiltered one.
  const Frame& f = tableFrame();
  const double clean_rms = sphereSurfaceRms(f, f.depth);
  EXPECT_LT(clean_rms, 5e-4);  // the icosphere's facets
  gp::DepthFilterParams median_only;
  median_only.median_kernel = 5;
  gp::DepthFilter median(median_only), full(declutterFilter());
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    gs::DepthNoise noise("depth", seed);
    const cv::Mat noisy = noise.noisy(f.depth);
    cv::Mat a, b;
    median.apply(noisy, a);
    full.apply(noisy, b);
    std::size_t n_noisy = 0, n_full = 0;
    const double rms_noisy = sphereSurfaceRms(f, noisy, &n_noisy);
    const double rms_median = sphereSurfaceRms(f, a);
    const double rms_full = sphereSurfaceRms(f, b, &n_full);
    EXPECT_GT(rms_noisy, 0.005);  // σ = 1 cm along the ray, less along the sphere normal
    EXPECT_LT(rms_median, 0.35 * rms_noisy);
    EXPECT_LT(rms_full, 0.35 * rms_noisy);
    EXPECT_GT(static_cast<double>(n_full), 0.5 * static_cast<double>(n_noisy));  // most of it stays
  }
}

TEST(DepthFilter, NoiseGateRunsTheMedianOnlyOnPerPixelNoise) {
  // median_min_noise: σ̂ = 1.4826 · MAD(d − median d). Clean, dex (gain + smooth offset) and
  // blurred depth estimate far below 2 mm and keep their pixels untouched by the median;
  // per-pixel N(0, 1 cm) noise estimates near 1 cm and is filtered.
  const Frame& f = tableFrame();
  gp::DepthFilterParams gated;
  gated.median_kernel = 5;
  gated.median_min_noise = 0.002f;
  gp::DepthFilter filter(gated);
  cv::Mat out;
  filter.apply(f.depth, out);
  EXPECT_FALSE(filter.stats().median_applied);
  EXPECT_LT(filter.stats().noise_estimate, 1e-4);
  for (const char* model : {"dex", "blur"}) {
    SCOPED_TRACE(model);
    gs::DepthNoise noise(model, 4);
    const cv::Mat noisy = noise.noisy(f.depth);
    filter.apply(noisy, out);
    EXPECT_FALSE(filter.stats().median_applied) << filter.stats().noise_estimate;
    EXPECT_LT(filter.stats().noise_estimate, 1e-3);
    // Unfiltered: the output is the input (same NaN pattern, same values).
    cv::Mat diff;
    cv::absdiff(cv::Mat(noisy), out, diff);
    cv::patchNaNs(diff, 0.0);
    EXPECT_EQ(cv::countNonZero(diff > 0.0), 0);
  }
  gs::DepthNoise noise("depth", 4);
  const cv::Mat noisy = noise.noisy(f.depth);
  filter.apply(noisy, out);
  EXPECT_TRUE(filter.stats().median_applied);
  EXPECT_NEAR(filter.stats().noise_estimate, 0.01, 0.004);
  EXPECT_LT(sphereSurfaceRms(f, out), 0.35 * sphereSurfaceRms(f, noisy));
  gated.median_min_noise = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(gp::DepthFilter{gated}, std::invalid_argument);
}

TEST(DepthFilter, RemovesFlyingPixelsOfASyntheticStep) {
  // A fronto-parallel plane at 0.5 m with a square at 0.4 m in front, and one column of mixed
  // depths (0.45 m) between them on the left edge: a flying pixel column.
  cv::Mat depth(60, 80, CV_32FC1, cv::Scalar(0.5f));
  depth(cv::Rect(30, 20, 20, 20)).setTo(0.4f);
  depth(cv::Rect(29, 20, 1, 20)).setTo(0.45f);
  gp::DepthFilterParams p;
  p.jump_edge_threshold = 0.02f;
  p.jump_edge_radius = 1;
  gp::DepthFilter filter(p);
  cv::Mat out;
  filter.apply(depth, out);
  for (int v = 21; v < 39; ++v) {
    EXPECT_TRUE(std::isnan(out.at<float>(v, 29))) << "flying pixel kept at row " << v;
    EXPECT_TRUE(std::isnan(out.at<float>(v, 30))) << "rim pixel kept at row " << v;  // r = 1 rim
    EXPECT_FLOAT_EQ(out.at<float>(v, 35), 0.4f);  // inside the square
    EXPECT_FLOAT_EQ(out.at<float>(v, 10), 0.5f);  // background
    EXPECT_FLOAT_EQ(out.at<float>(v, 27), 0.5f);  // two pixels from the step
  }
  EXPECT_GT(filter.stats().jump_edge_invalid, 18u * 3u);
  EXPECT_LT(filter.stats().jump_edge_invalid, 200u);
  // A tilted plane (1 mm per pixel at 0.5 m, i.e. seen at ≈ 45°) is a surface, not an edge.
  cv::Mat ramp(60, 80, CV_32FC1);
  for (int v = 0; v < ramp.rows; ++v)
    for (int u = 0; u < ramp.cols; ++u)
      ramp.at<float>(v, u) = 0.45f + 0.001f * static_cast<float>(u);
  EXPECT_EQ(filter.apply(ramp, out), 60u * 80u);
}

TEST(DepthFilter, RemovesTheMixedEdgeDepthsOfBlur) {
  // "blur" (5 × 5 Gaussian, σ 1.5 px) mixes object and background depths along every silhouette:
  // pixels whose depth is far from both. Count the valid pixels more than 5 mm from the clean
  // depth.
  const Frame& f = tableFrame();
  gs::DepthNoise blur("blur", 1);
  const cv::Mat noisy = blur.noisy(f.depth);
  gp::DepthFilter filter(declutterFilter()), wide(wideFilter());
  cv::Mat out, out_wide;
  filter.apply(noisy, out);
  wide.apply(noisy, out_wide);
  // Only near the objects (within 5 px of a silhouette): far out on the table, blurring a plane
  // seen at a grazing angle moves depth by itself (depth is not linear in the pixel there).
  cv::Mat near_objects;
  cv::dilate(f.mask > 0, near_objects, cv::Mat::ones(11, 11, CV_8U));
  auto mixed = [&](const cv::Mat& d) {
    std::size_t n = 0;
    for (int v = 0; v < d.rows; ++v)
      for (int u = 0; u < d.cols; ++u) {
        const float x = d.at<float>(v, u), c = f.depth.at<float>(v, u);
        if (near_objects.at<std::uint8_t>(v, u) && std::isfinite(x) && std::isfinite(c) &&
            std::abs(x - c) > 0.005f)
          ++n;
      }
    return n;
  };
  const std::size_t before = mixed(noisy), after = mixed(out), after_wide = mixed(out_wide);
  EXPECT_GT(before, 2000u);
  EXPECT_LT(static_cast<double>(after), 0.1 * static_cast<double>(before))
      << before << " -> " << after;
  EXPECT_LT(static_cast<double>(after_wide), 0.05 * static_cast<double>(before))
      << before << " -> " << after_wide;

  // In the cloud: object clusters no longer carry points in free space behind their edges.
  const gp::SegmentationResult plain = segmentFrame(f, noisy);
  const gp::SegmentationResult filtered = segmentFrame(f, out);
  EXPECT_EQ(filtered.objects.size(), 5u) << filtered.message;
  const double far_plain = farFraction(f, plain), far_filtered = farFraction(f, filtered);
  EXPECT_GT(far_plain, 0.03);
  EXPECT_LT(far_filtered, 0.1 * far_plain) << far_plain << " -> " << far_filtered;
}

TEST(DepthFilter, PerPixelNoiseWithTheFilterStillGivesEveryObject) {
  // 1 cm per-pixel noise: unfiltered, about half the clustered points lie more than 5 mm off the
  // surfaces (fuzz along the rays, table speckle above the 1 cm band). Filtered, almost none,
  // and every object still has its cluster. With r = 1 (config/tools/declutter.yaml) exactly five
  // clusters, each near its object's visible centroid; r = 2 also cuts noisy faces seen at
  // grazing angles, so the lying can may come in two pieces.
  const Frame& f = tableFrame();
  std::vector<Eigen::Vector3f> truth;
  for (const auto& [id, pts] : visiblePoints(f, 0.01f)) truth.push_back(voxelMean(pts, 0.003f));
  ASSERT_EQ(truth.size(), 5u);
  gp::DepthFilter filter(wideFilter()), filter_r1(declutterFilter());
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    gs::DepthNoise noise("depth", seed);
    const cv::Mat noisy = noise.noisy(f.depth);
    cv::Mat out, out_r1;
    filter.apply(noisy, out);
    filter_r1.apply(noisy, out_r1);
    const gp::SegmentationResult plain = segmentFrame(f, noisy);
    const gp::SegmentationResult filtered = segmentFrame(f, out);
    const gp::SegmentationResult filtered_r1 = segmentFrame(f, out_r1);
    const double far_plain = farFraction(f, plain);
    EXPECT_GT(far_plain, 0.3);
    EXPECT_LT(farFraction(f, filtered), 0.05) << "unfiltered: " << far_plain;
    EXPECT_LT(farFraction(f, filtered_r1), 0.05) << "unfiltered: " << far_plain;
    EXPECT_TRUE(filtered.table.found) << filtered.message;
    EXPECT_GE(filtered.objects.size(), 5u) << filtered.message;
    EXPECT_LE(filtered.objects.size(), 7u) << filtered.message;
    ASSERT_EQ(filtered_r1.objects.size(), 5u) << filtered_r1.message;
    for (const auto& t : truth) {
      float best = 1e9f;
      for (const auto& o : filtered_r1.objects) best = std::min(best, (o.centroid - t).norm());
      EXPECT_LT(best, 0.01f) << "no cluster for the object at " << t.transpose();
    }
  }
}

TEST(DepthFilter, FillsRimHolesFromTheNearerSurfaceOnly) {
  // Background at 0.5 m, a square at 0.4 m, and a 3-pixel invalid band around the square (what
  // active stereo's window test leaves at a silhouette). r = 4 fills the band with the square's
  // depth (the nearer surface, conservative for collision checks); a hole wider than 2r stays.
  cv::Mat depth(80, 100, CV_32FC1, cv::Scalar(0.5f));
  depth(cv::Rect(27, 17, 26, 26)).setTo(kNaN);
  depth(cv::Rect(30, 20, 20, 20)).setTo(0.4f);
  depth(cv::Rect(70, 10, 20, 60)).setTo(kNaN);  // 20 px wide: far more than 2r = 8
  gp::DepthFilterParams p;
  p.fill_holes_radius = 4;
  EXPECT_TRUE(p.enabled());
  gp::DepthFilter filter(p);
  cv::Mat out;
  filter.apply(depth, out);
  for (int v = 17; v < 43; ++v) {
    for (int u = 27; u < 53; ++u) {
      ASSERT_FALSE(std::isnan(out.at<float>(v, u))) << "hole left at " << v << ", " << u;
      EXPECT_FLOAT_EQ(out.at<float>(v, u), 0.4f) << v << ", " << u;  // never the background's 0.5
    }
  }
  EXPECT_FLOAT_EQ(out.at<float>(40, 10), 0.5f);  // untouched background
  EXPECT_FLOAT_EQ(out.at<float>(40, 35), 0.4f);  // untouched square
  EXPECT_FLOAT_EQ(out.at<float>(40, 72), 0.5f);  // the wide hole's rim: filled from the left ...
  EXPECT_TRUE(
      std::isnan(out.at<float>(40, 80)));  // ... its middle, 6 px from every valid pixel, not
  const std::size_t band = 26u * 26u - 20u * 20u;
  EXPECT_EQ(filter.stats().holes_filled, band + 2u * 4u * 60u + 2u * 4u * (20u - 8u));
  EXPECT_EQ(filter.stats().output_valid, filter.stats().input_valid + filter.stats().holes_filled);
  // Off: the band stays.
  gp::DepthFilter off(gp::DepthFilterParams{});
  off.apply(depth, out);
  EXPECT_TRUE(std::isnan(out.at<float>(18, 28)));
}

TEST(OcclusionShadow, ColumnsBelowFillTheSpaceUnderTheVisiblePointsDownToTheTable) {
  Eigen::Matrix3Xf points(3, 3);
  points.col(0) << 0.1f, 0.1f, 0.05f;
  points.col(1) << 0.1001f, 0.1f, 0.0501f;  // same voxel: one column
  points.col(2) << 0.2f, 0.1f, 0.02f;
  const double step = 0.004;
  const Eigen::Matrix3Xd below = gp::columnsBelow(points, 0.001, step, step);
  int under_first = 0, under_last = 0;
  for (Eigen::Index i = 0; i < below.cols(); ++i) {
    const Eigen::Vector3d q = below.col(i);
    EXPECT_GE(q.z(), 0.001);
    if (std::abs(q.x() - 0.1) < 1e-6) {
      EXPECT_LT(q.z(), 0.05);
      ++under_first;
    } else {
      EXPECT_NEAR(q.x(), 0.2, 1e-6);
      EXPECT_LT(q.z(), 0.02);
      ++under_last;
    }
  }
  EXPECT_EQ(under_first, 12);  // 0.046 .. 0.002
  EXPECT_EQ(under_last, 4);    // 0.016 .. 0.004
  EXPECT_THROW(gp::columnsBelow(points, 0.0, 0.0, step), std::invalid_argument);
  EXPECT_EQ(gp::columnsBelow(Eigen::Matrix3Xf(3, 0), 0.0, step, step).cols(), 0);
}

TEST(OcclusionShadow, ExtrudesAlongTheRayAwayFromTheCameraAndSparesTheTarget) {
  // Camera 0.5 m above and 0.5 m in front of a point at 5 cm height: the shadow runs along the
  // ray (down and away), in step spacing, up to `depth`, and stops at min_z.
  const Eigen::Vector3d camera(0.0, -0.5, 0.55);
  Eigen::Matrix3Xd obstacles(3, 2);
  obstacles.col(0) = Eigen::Vector3d(0.0, 0.0, 0.05);
  obstacles.col(1) = Eigen::Vector3d(0.2, 0.0, 0.05);
  gp::OcclusionShadowParams p;
  p.depth = 0.03;
  p.step = 0.005;
  p.voxel = 0.001;
  p.min_z = 0.0;
  const Eigen::Matrix3Xf no_target;
  const Eigen::Matrix3Xd all = gp::occlusionShadow(obstacles, no_target, camera, p);
  ASSERT_EQ(all.cols(), 12);  // 6 steps of 5 mm behind each of the two points
  for (Eigen::Index i = 0; i < all.cols(); ++i) {
    const Eigen::Vector3d q = all.col(i);
    const Eigen::Vector3d origin = obstacles.col(i < 6 ? 0 : 1);
    const Eigen::Vector3d ray = (origin - camera).normalized();
    EXPECT_NEAR(((q - origin) - (q - origin).dot(ray) * ray).norm(), 0.0, 1e-12);  // on the ray
    EXPECT_GT((q - origin).dot(ray), 0.0);  // behind the point
    EXPECT_LE((q - origin).norm(), p.depth + 1e-12);
    EXPECT_LT(q.z(), origin.z());  // the camera looks down
  }
  // min_z cuts the shadow where it would go under the table.
  p.min_z = 0.04;
  const Eigen::Matrix3Xd cut = gp::occlusionShadow(obstacles, no_target, camera, p);
  EXPECT_GT(cut.cols(), 0);
  EXPECT_LT(cut.cols(), all.cols());
  for (Eigen::Index i = 0; i < cut.cols(); ++i) EXPECT_GE(cut(2, i), 0.04);
  // A point within target_clearance of the target is not extruded; one farther away is.
  p.min_z = 0.0;
  Eigen::Matrix3Xf target(3, 1);
  target.col(0) = Eigen::Vector3f(0.0f, 0.004f, 0.05f);
  p.target_clearance = 0.006;
  const Eigen::Matrix3Xd spared = gp::occlusionShadow(obstacles, target, camera, p);
  ASSERT_EQ(spared.cols(), 6);
  EXPECT_GT(spared(0, 0), 0.15);  // only the shadow of the point at x = 0.2
  // A coarse voxel merges nearby shadow points; NaN points are ignored.
  Eigen::Matrix3Xd with_nan = obstacles;
  with_nan(0, 1) = std::numeric_limits<double>::quiet_NaN();
  p.voxel = 0.5;
  EXPECT_EQ(gp::occlusionShadow(with_nan, no_target, camera, p).cols(), 1);
  p.step = 0.0;
  EXPECT_THROW(gp::occlusionShadow(obstacles, no_target, camera, p), std::invalid_argument);
}

TEST(DepthFilter, RejectsBadParamsAndInputs) {
  gp::DepthFilterParams p;
  p.fill_holes_radius = 9;
  EXPECT_THROW(gp::DepthFilter{p}, std::invalid_argument);
  p.fill_holes_radius = -1;
  EXPECT_THROW(gp::DepthFilter{p}, std::invalid_argument);
  p = {};
  p.median_kernel = 7;
  EXPECT_THROW(gp::DepthFilter{p}, std::invalid_argument);
  p = {};
  p.jump_edge_radius = 0;
  EXPECT_THROW(gp::DepthFilter{p}, std::invalid_argument);
  p = {};
  p.jump_edge_threshold = kNaN;
  EXPECT_THROW(gp::DepthFilter{p}, std::invalid_argument);
  p = {};
  p.smooth_sigma = 9.0f;
  EXPECT_THROW(gp::DepthFilter{p}, std::invalid_argument);
  gp::DepthFilter filter(declutterFilter());
  cv::Mat out;
  EXPECT_THROW(filter.apply(cv::Mat(), out), std::invalid_argument);
  EXPECT_THROW(filter.apply(cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)), out), std::invalid_argument);
  cv::Mat same(4, 4, CV_32FC1, cv::Scalar(0.5f));
  EXPECT_THROW(filter.apply(same, same), std::invalid_argument);
}

}  // namespace
