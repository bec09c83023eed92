// The single-pass perception core against the previous implementation (reference_perception.h)
// on rendered frames of the GIGA side view under every depth noise model:
//   * DepthFilter: bit-identical output images and the same stats (σ̂ included) for the
//     configurations the project uses and the other kernel sizes / radii;
//   * DepthSegmenter (back-projection fused with the crop, radix voxel grid, cursor clustering)
//     equals segmentObjects on the organised cloud exactly, and the previous pipeline
//     (pcl::VoxelGrid) up to the voxel centroids' summation order: the same voxels in the same
//     order, centroids within 1e-6 m (float sums of a few points in another order differ in the
//     last bits), the same table, objects and point counts;
//   * the table RANSAC (PCL's RandomSampleConsensus on a model with vectorised distance loops)
//     equals pcl::SACSegmentation's exactly, also for points on the inlier threshold;
//   * euclideanClustersOnGrid equals the previous grid clustering exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "../sim/test_meshes.h"
#include "graspldm_ros/perception/depth_filter.h"
#include "graspldm_ros/perception/depth_segmenter.h"
#include "graspldm_ros/perception/depth_to_cloud.h"
#include "graspldm_ros/perception/object_segmentation.h"
#include "graspldm_ros/sim/depth_noise.h"
#include "graspldm_ros/sim/depth_renderer.h"
#include "graspldm_ros/sim/pinhole_camera.h"
#include "reference_perception.h"

namespace gp = graspldm_ros::perception;
namespace gs = graspldm_ros::sim;

namespace {

using graspldm_ros::sim::testing::pose;

/// Table + five objects in the 0.30 m workspace (bench_perception's scene).
std::vector<gs::SceneMesh> scene() {
  namespace t = gs::testing;
  std::vector<gs::SceneMesh> s;
  s.push_back(gs::makePlane(0));
  s.push_back(t::sceneMesh(1, pose(0.07, 0.09, 0.035, 0.0), t::icosphere(0.035, 3)));
  s.push_back(t::sceneMesh(2, pose(0.20, 0.08, 0.03, 0.5), t::box({0.04, 0.025, 0.03}, 8)));
  s.push_back(t::sceneMesh(3, pose(0.15, 0.20, 0.05, 0.0), t::cylinder(0.03, 0.10, 32, 12)));
  s.push_back(t::sceneMesh(4, pose(0.245, 0.22, 0.02, -0.3), t::box({0.03, 0.03, 0.02}, 8)));
  s.push_back(
      t::sceneMesh(5, pose(0.05, 0.225, 0.025, 0.2, 1.5707963), t::cylinder(0.025, 0.09, 32, 12)));
  return s;
}

struct Frame {
  gs::CameraIntrinsics intrinsics;
  Eigen::Isometry3f world_from_camera;
  cv::Mat depth;
};

Frame render(const std::string& noise, unsigned seed) {
  Frame f;
  const Eigen::Isometry3d camera_from_world = gs::SphereViewpoint::gigaSideView().cameraFromWorld();
  f.world_from_camera = camera_from_world.inverse().cast<float>();
  gs::DepthRenderer renderer(f.intrinsics);
  renderer.render(scene(), camera_from_world, f.depth);
  gs::DepthNoise(noise, seed).apply(f.depth);
  return f;
}

const std::vector<std::string>& noises() {
  static const std::vector<std::string> n = {"none", "dex", "lateral", "blur", "depth", "stereo"};
  return n;
}

/// Same size, same NaN pixels, same values.
void expectIdentical(const cv::Mat& a, const cv::Mat& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  std::size_t differing = 0;
  for (int v = 0; v < a.rows; ++v) {
    for (int u = 0; u < a.cols; ++u) {
      const float x = a.at<float>(v, u), y = b.at<float>(v, u);
      if (!((x == y) || (x != x && y != y))) ++differing;
    }
  }
  EXPECT_EQ(differing, 0u) << what;
}

gp::DepthFilterParams declutterFilter() {
  gp::DepthFilterParams p;  // config/tools/declutter.yaml
  p.median_kernel = 5;
  p.median_min_noise = 0.002f;
  p.jump_edge_threshold = 0.02f;
  p.jump_edge_radius = 1;
  return p;
}

void expectSameFilter(const gp::DepthFilterParams& params, const cv::Mat& depth,
                      const std::string& what) {
  gp::DepthFilter current(params);
  gp::reference::DepthFilter previous(params);
  cv::Mat a, b;
  // Twice: the second call reuses the scratch images of the first.
  for (int pass = 0; pass < 2; ++pass) {
    EXPECT_EQ(current.apply(depth, a), previous.apply(depth, b)) << what;
    expectIdentical(a, b, what);
    const gp::DepthFilterStats& s = current.stats();
    const gp::DepthFilterStats& r = previous.stats();
    EXPECT_EQ(s.input_valid, r.input_valid) << what;
    EXPECT_EQ(s.median_applied, r.median_applied) << what;
    EXPECT_EQ(s.median_invalid, r.median_invalid) << what;
    EXPECT_TRUE(s.noise_estimate == r.noise_estimate ||
                (std::isnan(s.noise_estimate) && std::isnan(r.noise_estimate)))
        << what << ": " << s.noise_estimate << " vs " << r.noise_estimate;
    EXPECT_EQ(s.jump_edge_invalid, r.jump_edge_invalid) << what;
    EXPECT_EQ(s.holes_filled, r.holes_filled) << what;
    EXPECT_EQ(s.output_valid, r.output_valid) << what;
  }
}

void expectSameSegmentation(const gp::SegmentationResult& a, const gp::SegmentationResult& b,
                            float tolerance, const std::string& what) {
  EXPECT_EQ(a.input_points, b.input_points) << what;
  EXPECT_EQ(a.finite_points, b.finite_points) << what;
  EXPECT_EQ(a.cropped_points, b.cropped_points) << what;
  EXPECT_EQ(a.above_table_points, b.above_table_points) << what;
  EXPECT_EQ(a.message, b.message) << what;
  ASSERT_EQ(a.scene.cols(), b.scene.cols()) << what;
  if (a.scene.cols() > 0) {
    EXPECT_LE((a.scene - b.scene).cwiseAbs().maxCoeff(), tolerance) << what;
  }
  EXPECT_EQ(a.table.found, b.table.found) << what;
  EXPECT_EQ(a.table.inlier_count, b.table.inlier_count) << what;
  EXPECT_NEAR(a.table.a, b.table.a, 10 * tolerance) << what;
  EXPECT_NEAR(a.table.b, b.table.b, 10 * tolerance) << what;
  EXPECT_NEAR(a.table.c, b.table.c, 10 * tolerance) << what;
  EXPECT_NEAR(a.table.d, b.table.d, 10 * tolerance) << what;
  EXPECT_EQ(a.depth_scale, b.depth_scale) << what;
  ASSERT_EQ(a.objects.size(), b.objects.size()) << what;
  for (std::size_t k = 0; k < a.objects.size(); ++k) {
    const gp::SegmentedObject &x = a.objects[k], &y = b.objects[k];
    EXPECT_EQ(x.id, y.id) << what;
    ASSERT_EQ(x.points.cols(), y.points.cols()) << what << " object " << k;
    EXPECT_LE((x.points - y.points).cwiseAbs().maxCoeff(), tolerance) << what << " object " << k;
    EXPECT_LE((x.centroid - y.centroid).cwiseAbs().maxCoeff(), tolerance) << what;
    EXPECT_LE((x.obb_half_extents - y.obb_half_extents).cwiseAbs().maxCoeff(), 10 * tolerance)
        << what;
  }
}

}  // namespace

TEST(PerceptionReference, DepthFilterIsBitIdenticalOnEveryNoiseModel) {
  for (const std::string& noise : noises()) {
    const Frame f = render(noise, 7);
    expectSameFilter(declutterFilter(), f.depth, noise + ", declutter filter");
    gp::DepthFilterParams always = declutterFilter();
    always.median_min_noise = 0.0f;
    expectSameFilter(always, f.depth, noise + ", median always");
    gp::DepthFilterParams three = declutterFilter();
    three.median_kernel = 3;
    three.median_min_noise = 1e-4f;
    three.jump_edge_radius = 2;
    expectSameFilter(three, f.depth, noise + ", median 3 gated at 0.1 mm, r = 2");
    gp::DepthFilterParams wide;
    wide.jump_edge_threshold = 0.01f;
    wide.jump_edge_radius = 3;
    wide.fill_holes_radius = 4;
    expectSameFilter(wide, f.depth, noise + ", r = 3 + hole filling");
  }
}

TEST(PerceptionReference, DepthFilterIsBitIdenticalOnOddSizesAndRandomDepth) {
  // Sizes that are no multiple of the eight-pixel steps, random valid / invalid pixels and depth
  // steps everywhere: every border and tail path of the sampled median and the jump-edge test.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> depth(0.3f, 0.9f), chance(0.0f, 1.0f);
  for (const cv::Size size :
       {cv::Size(37, 23), cv::Size(640, 480), cv::Size(5, 9), cv::Size(1, 1), cv::Size(18, 2)}) {
    cv::Mat image(size, CV_32FC1);
    for (int v = 0; v < size.height; ++v)
      for (int u = 0; u < size.width; ++u)
        image.at<float>(v, u) = chance(rng) < 0.15f ? 0.0f : depth(rng);
    const std::string what = std::to_string(size.width) + "x" + std::to_string(size.height);
    for (const int kernel : {3, 5}) {
      for (const int radius : {1, 2, 3}) {
        gp::DepthFilterParams p;
        p.median_kernel = kernel;
        p.median_min_noise = 0.5f;  // gate closed: only the sampled medians decide
        p.jump_edge_threshold = 0.05f;
        p.jump_edge_radius = radius;
        expectSameFilter(p, image, what + " gated");
        p.median_min_noise = 1e-4f;  // gate open
        expectSameFilter(p, image, what + " open");
      }
    }
  }
}

TEST(PerceptionReference, DepthSegmenterEqualsSegmentObjectsExactly) {
  for (const std::string& noise : noises()) {
    const Frame f = render(noise, 11);
    gp::DepthFilter filter(declutterFilter());
    cv::Mat filtered;
    filter.apply(f.depth, filtered);
    const gp::DepthToCloud converter(f.intrinsics);
    pcl::PointCloud<pcl::PointXYZ> cloud;
    converter.convert(filtered, cloud, &f.world_from_camera);
    gp::DepthSegmenter segmenter(f.intrinsics);
    const gp::SegmentationParams params;
    for (int pass = 0; pass < 2; ++pass) {
      expectSameSegmentation(segmenter.segment(filtered, f.world_from_camera, params),
                             gp::segmentObjects(cloud, params), 0.0f, noise);
    }
    gp::SegmentationParams scaled = params;
    scaled.correct_depth_scale = true;
    scaled.setCameraOrigin(f.world_from_camera.translation());
    expectSameSegmentation(segmenter.segment(filtered, f.world_from_camera, scaled),
                           gp::segmentObjects(cloud, scaled), 0.0f, noise + ", depth scale");
  }
}

TEST(PerceptionReference, DepthSegmenterEqualsSegmentObjectsOn16UC1AndOddWidths) {
  const Frame f = render("dex", 4);
  cv::Mat millimetres(f.depth.size(), CV_16UC1);
  for (int v = 0; v < f.depth.rows; ++v) {
    for (int u = 0; u < f.depth.cols; ++u) {
      const float d = f.depth.at<float>(v, u);
      millimetres.at<std::uint16_t>(v, u) =
          std::isfinite(d) && d > 0.0f ? static_cast<std::uint16_t>(d * 1000.0f + 0.5f) : 0;
    }
  }
  for (const int width : {640, 637, 630}) {
    gs::CameraIntrinsics k = f.intrinsics;
    k.width = width;  // the left `width` columns (a non-continuous ROI), same principal point
    const cv::Mat* images[] = {&f.depth, &millimetres};
    for (const cv::Mat* image : images) {
      const cv::Mat roi = (*image)(cv::Rect(0, 0, width, image->rows));
      pcl::PointCloud<pcl::PointXYZ> cloud;
      gp::DepthToCloud(k).convert(roi, cloud, &f.world_from_camera);
      gp::DepthSegmenter segmenter(k);
      const std::string what = std::to_string(width) + (image == &f.depth ? " 32FC1" : " 16UC1");
      const gp::SegmentationParams params;
      const gp::SegmentationResult current = segmenter.segment(roi, f.world_from_camera, params);
      EXPECT_GE(current.objects.size(), 4u) << what;
      expectSameSegmentation(current, gp::segmentObjects(cloud, params), 0.0f, what);
    }
  }
}

TEST(PerceptionReference, CurrentPipelineMatchesThePreviousOneOnEveryNoiseModel) {
  for (const std::string& noise : noises()) {
    for (const unsigned seed : {1u, 2u}) {
      const Frame f = render(noise, seed);
      const std::string what = noise + " seed " + std::to_string(seed);
      gp::DepthFilter filter(declutterFilter());
      gp::reference::DepthFilter previous_filter(declutterFilter());
      cv::Mat filtered, previous_filtered;
      filter.apply(f.depth, filtered);
      previous_filter.apply(f.depth, previous_filtered);
      const gp::DepthToCloud converter(f.intrinsics);
      pcl::PointCloud<pcl::PointXYZ> cloud;
      converter.convert(previous_filtered, cloud, &f.world_from_camera);
      gp::DepthSegmenter segmenter(f.intrinsics);
      for (const float leaf : {0.003f, 0.0f, 0.005f}) {
        gp::SegmentationParams params;
        params.voxel_leaf = leaf;
        const gp::SegmentationResult current =
            segmenter.segment(filtered, f.world_from_camera, params);
        EXPECT_GE(current.objects.size(), 4u) << what;
        // Without the voxel grid the scene is the cropped cloud itself: everything exact.
        expectSameSegmentation(current, gp::reference::segmentObjects(cloud, params),
                               leaf > 0.0f ? 1e-6f : 0.0f, what + " leaf " + std::to_string(leaf));
      }
    }
  }
}

TEST(PerceptionReference, GridClusteringEqualsThePreviousGridClustering) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    // Clumps of points on a few scales, so that cells hold 0 .. many points.
    std::uniform_real_distribution<float> centre(-0.2f, 0.2f), spread(0.0f, 0.02f);
    std::normal_distribution<float> offset(0.0f, 1.0f);
    pcl::PointCloud<pcl::PointXYZ> cloud;
    for (int clump = 0; clump < 12; ++clump) {
      const float cx = centre(rng), cy = centre(rng), cz = centre(rng), s = spread(rng);
      for (int i = 0; i < 150; ++i) {
        cloud.push_back(
            pcl::PointXYZ(cx + s * offset(rng), cy + s * offset(rng), cz + s * offset(rng)));
      }
    }
    for (const float tolerance : {0.002f, 0.005f, 0.02f}) {
      std::vector<std::vector<int>> current, previous;
      ASSERT_TRUE(gp::euclideanClustersOnGrid(cloud, tolerance, 3, 1000, current));
      ASSERT_TRUE(gp::reference::euclideanClustersOnGrid(cloud, tolerance, 3, 1000, previous));
      EXPECT_EQ(current, previous) << "trial " << trial << " tolerance " << tolerance;
    }
  }
}

TEST(PerceptionReference, TableRansacEqualsSacSegmentationOnTheThreshold) {
  // A table at z = 0 with points at every height around ± the inlier threshold (the float
  // 0.005f, compared as a double), a tilted ramp and some clutter above it.
  const float threshold = 0.005f;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> xy(0.0f, 0.3f), height(0.02f, 0.1f);
  for (int trial = 0; trial < 6; ++trial) {
    pcl::PointCloud<pcl::PointXYZ> cloud;
    for (int i = 0; i < 3000; ++i) cloud.push_back(pcl::PointXYZ(xy(rng), xy(rng), 0.0f));
    for (int i = 0; i < 400; ++i) {
      float z = threshold;
      for (int step = 0; step < i % 5; ++step) z = std::nextafter(z, 0.0f);
      for (int step = 0; step < (i / 5) % 3; ++step) z = std::nextafter(z, 1.0f);
      cloud.push_back(pcl::PointXYZ(xy(rng), xy(rng), (i % 2 == 0) ? z : -z));
    }
    for (int i = 0; i < 800; ++i) {
      const float x = xy(rng);
      cloud.push_back(pcl::PointXYZ(x, xy(rng), 0.004f + 0.01f * x * static_cast<float>(trial)));
    }
    for (int i = 0; i < 600; ++i) cloud.push_back(pcl::PointXYZ(xy(rng), xy(rng), height(rng)));
    gp::SegmentationParams params;
    params.voxel_leaf = 0.0f;
    params.table_distance_threshold = threshold;
    params.table_max_iterations = 200 + 100 * trial;
    params.min_cluster_size = 5;
    const gp::SegmentationResult current = gp::segmentObjects(cloud, params);
    const gp::SegmentationResult previous = gp::reference::segmentObjects(cloud, params);
    ASSERT_TRUE(previous.table.found) << previous.message;
    expectSameSegmentation(current, previous, 0.0f, "trial " + std::to_string(trial));
    EXPECT_EQ(current.table.a, previous.table.a);
    EXPECT_EQ(current.table.b, previous.table.b);
    EXPECT_EQ(current.table.c, previous.table.c);
    EXPECT_EQ(current.table.d, previous.table.d);
  }
}
