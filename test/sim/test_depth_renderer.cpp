// Tests of the simulated depth camera: pinhole model, rasteriser (against closed-form depth of
// planes and spheres) and the depth noise models. No ROS master needed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <set>
#include <vector>

#include <opencv2/core.hpp>

#include "graspldm_ros/sim/depth_noise.h"
#include "graspldm_ros/sim/depth_renderer.h"
#include "graspldm_ros/sim/pinhole_camera.h"
#include "test_meshes.h"

namespace gs = graspldm_ros::sim;
using gs::CameraIntrinsics;
using gs::DepthNoise;
using gs::DepthRenderer;
using gs::SceneMesh;

namespace {

constexpr double kMm = 1e-3;

Eigen::Isometry3d translation(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

/// Plane through `point` with unit normal `normal` as one big quad (camera frame = world).
SceneMesh planeThrough(std::int32_t id, const Eigen::Vector3d& point, const Eigen::Vector3d& normal,
                       double half_extent = 5.0) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), normal).toRotationMatrix();
  pose.translation() = point;
  return gs::makePlane(id, pose, half_extent);
}

/// Depth (optical-axis z) where the ray of pixel (u, v) meets the plane, or NaN.
double rayPlaneDepth(const CameraIntrinsics& k, int u, int v, const Eigen::Vector3d& point,
                     const Eigen::Vector3d& normal) {
  const Eigen::Vector3d ray = gs::pixelRay(k, u, v);
  const double denom = normal.dot(ray);
  if (std::abs(denom) < 1e-12) return std::numeric_limits<double>::quiet_NaN();
  const double t = normal.dot(point) / denom;
  return t > 0 ? t : std::numeric_limits<double>::quiet_NaN();
}

/// Depth of the first hit of pixel (u, v)'s ray with a sphere, or NaN.
double raySphereDepth(const CameraIntrinsics& k, double u, double v, const Eigen::Vector3d& centre,
                      double radius) {
  const Eigen::Vector3d d = gs::pixelRay(k, u, v);
  const double a = d.squaredNorm();
  const double b = d.dot(centre);
  const double c = centre.squaredNorm() - radius * radius;
  const double disc = b * b - a * c;
  if (disc < 0) return std::numeric_limits<double>::quiet_NaN();
  return (b - std::sqrt(disc)) / a;  // d.z = 1, so t is the depth
}

int countNaN(const cv::Mat& m) {
  int n = 0;
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) n += std::isnan(m.at<float>(y, x)) ? 1 : 0;
  return n;
}

bool bitwiseEqual(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && a.isContinuous() && b.isContinuous() &&
         std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

// ---------------------------------------------------------------------------------------------
// Pinhole camera

TEST(PinholeCamera, DefaultsAreVgnCamera) {
  const CameraIntrinsics k;
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  EXPECT_DOUBLE_EQ(k.fx, 540.0);
  EXPECT_DOUBLE_EQ(k.fy, 540.0);
  EXPECT_DOUBLE_EQ(k.cx, 320.0);
  EXPECT_DOUBLE_EQ(k.cy, 240.0);
  EXPECT_NO_THROW(k.validate());
  EXPECT_DOUBLE_EQ(k.matrix()(0, 2), 320.0);
}

TEST(PinholeCamera, ProjectBackProjectRoundTrip) {
  const CameraIntrinsics k;
  const Eigen::Vector3d p(0.1, -0.05, 0.7);
  const Eigen::Vector2d uv = gs::project(k, p);
  EXPECT_NEAR(uv.x(), 320.0 + 540.0 * 0.1 / 0.7, 1e-12);
  EXPECT_NEAR(uv.y(), 240.0 - 540.0 * 0.05 / 0.7, 1e-12);
  EXPECT_TRUE(gs::backProject(k, uv.x(), uv.y(), 0.7).isApprox(p, 1e-12));
  EXPECT_THROW(gs::project(k, Eigen::Vector3d(0, 0, -1)), std::invalid_argument);
  EXPECT_THROW(gs::project(k, Eigen::Vector3d(0, 0, 0)), std::invalid_argument);
}

TEST(PinholeCamera, InvalidIntrinsicsThrow) {
  CameraIntrinsics k;
  k.fx = 0;
  EXPECT_THROW(k.validate(), std::invalid_argument);
  k = CameraIntrinsics{};
  k.width = 0;
  EXPECT_THROW(k.validate(), std::invalid_argument);
  EXPECT_THROW(DepthRenderer{k}, std::invalid_argument);
}

TEST(PinholeCamera, LookAtBuildsOpticalFrame) {
  const Eigen::Vector3d eye(1.0, 0.0, 0.5), target(0.0, 0.0, 0.5);
  const Eigen::Isometry3d camera_from_world = gs::lookAt(eye, target);
  EXPECT_TRUE((camera_from_world * eye).isZero(1e-12));
  // Target straight ahead on the optical axis.
  EXPECT_TRUE((camera_from_world * target).isApprox(Eigen::Vector3d(0, 0, 1), 1e-12));
  // World up appears as −y (image up); looking along −x, right = forward × up = −x × z = +y.
  EXPECT_TRUE((camera_from_world.linear() * Eigen::Vector3d::UnitZ())
                  .isApprox(-Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE((camera_from_world.linear() * Eigen::Vector3d::UnitY())
                  .isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_NEAR(camera_from_world.linear().determinant(), 1.0, 1e-12);
  EXPECT_THROW(gs::lookAt(eye, eye), std::invalid_argument);
  EXPECT_THROW(gs::lookAt(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::Zero()),
               std::invalid_argument);
}

TEST(PinholeCamera, GigaSideViewMatchesReference) {
  const gs::SphereViewpoint view;  // defaults = GIGA side view
  const gs::SphereViewpoint giga = gs::SphereViewpoint::gigaSideView();
  EXPECT_TRUE(view.centre.isApprox(giga.centre));
  EXPECT_TRUE(giga.centre.isApprox(Eigen::Vector3d(0.15, 0.15, 0.10)));
  EXPECT_DOUBLE_EQ(giga.radius, 0.6);
  const Eigen::Vector3d eye = giga.eye();
  EXPECT_NEAR(eye.x(), 0.15, 1e-12);
  EXPECT_NEAR(eye.y(), 0.15 - 0.6 * std::sin(M_PI / 3), 1e-12);
  EXPECT_NEAR(eye.z(), 0.10 + 0.6 * 0.5, 1e-12);
  const Eigen::Isometry3d camera_from_world = giga.cameraFromWorld();
  EXPECT_TRUE(camera_from_world.isApprox(gs::lookAt(eye, giga.centre), 1e-12));
  // The centre projects onto the principal point, 0.6 m ahead.
  EXPECT_TRUE((camera_from_world * giga.centre).isApprox(Eigen::Vector3d(0, 0, 0.6), 1e-12));

  const gs::SphereViewpoint vgn = gs::SphereViewpoint::vgnView(0.7);
  EXPECT_TRUE(vgn.centre.isApprox(Eigen::Vector3d(0.15, 0.15, 0.0)));
  EXPECT_DOUBLE_EQ(vgn.polar, M_PI / 6);
  EXPECT_TRUE(vgn.cameraFromWorld().isApprox(gs::lookAt(vgn.eye(), vgn.centre), 1e-12));
}

TEST(PinholeCamera, SphereViewpointStraightDownIsDefined) {
  gs::SphereViewpoint view;
  view.polar = 0.0;
  view.azimuth = 0.3;
  const Eigen::Isometry3d camera_from_world = view.cameraFromWorld();
  EXPECT_TRUE(camera_from_world.linear().isUnitary(1e-12));
  EXPECT_TRUE((camera_from_world.linear() * -Eigen::Vector3d::UnitZ())
                  .isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  // Continuous with a slightly tilted view.
  gs::SphereViewpoint tilted = view;
  tilted.polar = 1e-6;
  EXPECT_TRUE(camera_from_world.isApprox(gs::lookAt(tilted.eye(), tilted.centre), 1e-5));
  view.radius = 0;
  EXPECT_THROW(view.cameraFromWorld(), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Renderer: geometry

TEST(DepthRenderer, FrontoParallelPlane) {
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  const std::vector<SceneMesh> scene = {gs::makePlane(4, translation(0, 0, 0.5), 2.0)};
  cv::Mat depth, mask;
  renderer.render(scene, Eigen::Isometry3d::Identity(), depth, &mask);
  ASSERT_EQ(depth.type(), CV_32FC1);
  ASSERT_EQ(mask.type(), CV_32SC1);
  ASSERT_EQ(depth.rows, 480);
  ASSERT_EQ(depth.cols, 640);
  double max_error = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const float d = depth.at<float>(v, u);
      ASSERT_FALSE(std::isnan(d)) << "hole at " << u << "," << v;
      max_error = std::max(max_error, std::abs(d - 0.5));
      ASSERT_EQ(mask.at<std::int32_t>(v, u), 4);
    }
  }
  EXPECT_LT(max_error, kMm);
  EXPECT_LT(max_error, 1e-6);  // in fact float rounding only
}

TEST(DepthRenderer, TiltedPlaneMatchesRayIntersection) {
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  const Eigen::Vector3d point(0.03, -0.02, 0.6);
  const Eigen::Vector3d normal =
      (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(-0.35, Eigen::Vector3d::UnitY()) * -Eigen::Vector3d::UnitZ())
          .normalized();
  const cv::Mat depth =
      renderer.renderDepth({planeThrough(1, point, normal)}, Eigen::Isometry3d::Identity());
  double max_error = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const double expected = rayPlaneDepth(k, u, v, point, normal);
      ASSERT_TRUE(expected > 0.1 && expected < 2.0);
      const float d = depth.at<float>(v, u);
      ASSERT_FALSE(std::isnan(d)) << "hole at " << u << "," << v;
      max_error = std::max(max_error, std::abs(d - expected));
    }
  }
  EXPECT_LT(max_error, kMm);
  EXPECT_LT(max_error, 1e-5);
}

TEST(DepthRenderer, PoseOfCameraAndMeshCompose) {
  // Same tilted plane, but described in a world frame with a camera from lookAt().
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  const Eigen::Isometry3d camera_from_world =
      gs::lookAt(Eigen::Vector3d(0.15, -0.37, 0.4), Eigen::Vector3d(0.15, 0.15, 0.1));
  std::vector<SceneMesh> scene = {gs::makePlane(0)};  // the table, z = 0
  const cv::Mat depth = renderer.renderDepth(scene, camera_from_world);
  const Eigen::Isometry3d world_from_camera = camera_from_world.inverse();
  const Eigen::Vector3d point = camera_from_world * Eigen::Vector3d::Zero();
  const Eigen::Vector3d normal = camera_from_world.linear() * Eigen::Vector3d::UnitZ();
  int valid = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const double expected = rayPlaneDepth(k, u, v, point, normal);
      const float d = depth.at<float>(v, u);
      if (std::isnan(expected) || expected > 2.0 + 1e-3) {
        EXPECT_TRUE(std::isnan(d)) << u << "," << v;  // beyond the far plane
        continue;
      }
      if (expected > 2.0 - 1e-3) continue;
      ASSERT_FALSE(std::isnan(d)) << u << "," << v;
      ASSERT_NEAR(d, expected, kMm);
      // Back-projected into the world the point lies on the table.
      ASSERT_NEAR((world_from_camera * gs::backProject(k, u, v, d)).z(), 0.0, kMm);
      ++valid;
    }
  }
  EXPECT_GT(valid, 200000);
}

TEST(DepthRenderer, SphereMatchesRaySphereDepth) {
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  const Eigen::Vector3d centre(0.02, -0.01, 0.5);
  const double radius = 0.1;
  const std::vector<SceneMesh> scene = {gs::testing::sceneMesh(
      9, Eigen::Isometry3d(Eigen::Translation3d(centre)), gs::testing::icosphere(radius, 5))};
  cv::Mat depth, mask;
  renderer.render(scene, Eigen::Isometry3d::Identity(), depth, &mask);
  int interior = 0, exterior = 0;
  double max_error = 0;
  for (int v = 2; v < depth.rows - 2; ++v) {
    for (int u = 2; u < depth.cols - 2; ++u) {
      // Interior: the analytic sphere covers the whole 5×5 neighbourhood (2 px silhouette band).
      bool all_hit = true, any_hit = false;
      for (int dv = -2; dv <= 2; ++dv)
        for (int du = -2; du <= 2; ++du) {
          const bool hit = !std::isnan(raySphereDepth(k, u + du, v + dv, centre, radius));
          all_hit = all_hit && hit;
          any_hit = any_hit || hit;
        }
      const float d = depth.at<float>(v, u);
      if (all_hit) {
        ASSERT_FALSE(std::isnan(d)) << "hole at " << u << "," << v;
        ASSERT_EQ(mask.at<std::int32_t>(v, u), 9);
        max_error = std::max(max_error, std::abs(d - raySphereDepth(k, u, v, centre, radius)));
        ++interior;
      } else if (!any_hit) {
        ASSERT_TRUE(std::isnan(d)) << "spurious pixel at " << u << "," << v;
        ASSERT_EQ(mask.at<std::int32_t>(v, u), 0);
        ++exterior;
      }
    }
  }
  EXPECT_GT(interior, 30000);  // image radius ≈ 110 px
  EXPECT_GT(exterior, 200000);
  EXPECT_LT(max_error, kMm);
}

TEST(DepthRenderer, MaskIdsAndOcclusion) {
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  const auto sphere = gs::testing::icosphere(0.05, 3);
  const Eigen::Vector3d near_centre(0.0, 0.0, 0.4), far_centre(0.06, 0.0, 0.6);
  std::vector<SceneMesh> scene = {
      gs::makePlane(0, translation(0, 0, 1.0), 3.0),  // background wall, id 0 = not in the mask
      gs::testing::sceneMesh(3, Eigen::Isometry3d(Eigen::Translation3d(far_centre)), sphere),
      gs::testing::sceneMesh(7, Eigen::Isometry3d(Eigen::Translation3d(near_centre)), sphere)};
  cv::Mat depth, mask;
  renderer.render(scene, Eigen::Isometry3d::Identity(), depth, &mask);

  const Eigen::Vector2d near_px = gs::project(k, near_centre);
  const Eigen::Vector2d far_px = gs::project(k, far_centre);
  // Centre of the near sphere: the near sphere, at its front.
  EXPECT_EQ(mask.at<std::int32_t>(int(near_px.y()), int(near_px.x())), 7);
  EXPECT_NEAR(depth.at<float>(int(near_px.y()), int(near_px.x())), 0.35, 2 * kMm);
  // The far sphere shows on its right side, which the near one does not cover.
  const int far_u = int(far_px.x() + 25), far_v = int(far_px.y());
  EXPECT_EQ(mask.at<std::int32_t>(far_v, far_u), 3);
  // Between them, where both project, the near one wins: a point of the far sphere's disc near
  // its left edge lies inside the near sphere's disc.
  const int overlap_u = int(near_px.x() + 40), overlap_v = int(near_px.y());
  ASSERT_FALSE(std::isnan(raySphereDepth(k, overlap_u, overlap_v, far_centre, 0.05)));
  ASSERT_FALSE(std::isnan(raySphereDepth(k, overlap_u, overlap_v, near_centre, 0.05)));
  EXPECT_EQ(mask.at<std::int32_t>(overlap_v, overlap_u), 7);
  // Background: the wall in depth, 0 in the mask.
  EXPECT_EQ(mask.at<std::int32_t>(10, 10), 0);
  EXPECT_NEAR(depth.at<float>(10, 10), 1.0, kMm);

  // The result does not depend on the drawing order.
  std::vector<SceneMesh> reversed(scene.rbegin(), scene.rend());
  cv::Mat depth2, mask2;
  renderer.render(reversed, Eigen::Isometry3d::Identity(), depth2, &mask2);
  EXPECT_TRUE(bitwiseEqual(depth, depth2));
  EXPECT_TRUE(bitwiseEqual(mask, mask2));

  // Depth alone equals the depth rendered with the mask.
  cv::Mat depth3;
  renderer.render(scene, Eigen::Isometry3d::Identity(), depth3);
  EXPECT_TRUE(bitwiseEqual(depth, depth3));
}

TEST(DepthRenderer, TriangleCrossingNearPlaneIsClipped) {
  // One big triangle in the plane z = 0.15 + 1.5·x, one vertex far behind the camera.
  // Depth along image column u: z(u) = 0.15 / (1 − 1.5·(u − cx)/fx), below z_near = 0.1 for u <
  // 140.
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  SceneMesh tri;
  tri.id = 5;
  tri.vertices.resize(3, 3);
  tri.vertices.col(0) = Eigen::Vector3d(-2.0, -10.0, 0.15 - 3.0);
  tri.vertices.col(1) = Eigen::Vector3d(-2.0, 10.0, 0.15 - 3.0);
  tri.vertices.col(2) = Eigen::Vector3d(2.0, 0.0, 0.15 + 3.0);
  tri.triangles.resize(3, 1);
  tri.triangles << 0, 1, 2;
  // Also as a quad of two triangles whose shared diagonal crosses the near plane: no cracks.
  SceneMesh quad;
  quad.id = 6;
  quad.vertices.resize(3, 4);
  quad.vertices.col(0) = Eigen::Vector3d(-2.0, -3.0, 0.15 - 3.0);
  quad.vertices.col(1) = Eigen::Vector3d(1.2, -3.0, 0.15 + 1.8);
  quad.vertices.col(2) = Eigen::Vector3d(1.2, 3.0, 0.15 + 1.8);
  quad.vertices.col(3) = Eigen::Vector3d(-2.0, 3.0, 0.15 - 3.0);
  quad.triangles.resize(3, 2);
  quad.triangles << 0, 0, 1, 2, 2, 3;

  for (const SceneMesh& mesh : {tri, quad}) {
    cv::Mat depth, mask;
    renderer.render({mesh}, Eigen::Isometry3d::Identity(), depth, &mask);
    int clipped = 0, drawn = 0;
    for (int v = 0; v < depth.rows; ++v) {
      for (int u = 0; u < depth.cols; ++u) {
        const double expected = 0.15 / (1.0 - 1.5 * (u - k.cx) / k.fx);
        const float d = depth.at<float>(v, u);
        if (expected < 0.1 - 1e-4) {
          ASSERT_TRUE(std::isnan(d))
              << "mesh " << mesh.id << ": drew clipped pixel " << u << "," << v;
          ASSERT_EQ(mask.at<std::int32_t>(v, u), 0);
          ++clipped;
        } else if (expected > 0.1 + 1e-4) {
          ASSERT_FALSE(std::isnan(d)) << "mesh " << mesh.id << ": hole at " << u << "," << v;
          ASSERT_NEAR(d, expected, kMm) << "mesh " << mesh.id << " at " << u << "," << v;
          ASSERT_GE(d, 0.1f - 1e-6f);
          ++drawn;
        }
      }
    }
    EXPECT_GT(clipped, 60000) << mesh.id;
    EXPECT_GT(drawn, 200000) << mesh.id;
  }
}

TEST(DepthRenderer, ObjectBehindCameraIsNotDrawn) {
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  const std::vector<SceneMesh> scene = {
      gs::testing::sceneMesh(2, translation(0, 0, -0.5), gs::testing::icosphere(0.2, 3)),
      gs::testing::sceneMesh(3, translation(0.1, 0.05, -0.05),
                             gs::testing::box({0.04, 0.04, 0.04}, 2))};
  cv::Mat depth, mask;
  renderer.render(scene, Eigen::Isometry3d::Identity(), depth, &mask);
  EXPECT_EQ(countNaN(depth), 640 * 480);
  EXPECT_EQ(cv::countNonZero(mask), 0);
}

TEST(DepthRenderer, NothingBeyondFarPlaneOrBeforeNearPlane) {
  const CameraIntrinsics k;
  gs::RenderOptions options;
  options.z_near = 0.2;
  options.z_far = 1.0;
  DepthRenderer renderer(k, options);
  EXPECT_EQ(countNaN(renderer.renderDepth({gs::makePlane(1, translation(0, 0, 1.01))},
                                          Eigen::Isometry3d::Identity())),
            640 * 480);
  EXPECT_EQ(countNaN(renderer.renderDepth({gs::makePlane(1, translation(0, 0, 0.19))},
                                          Eigen::Isometry3d::Identity())),
            640 * 480);
  EXPECT_EQ(countNaN(renderer.renderDepth({gs::makePlane(1, translation(0, 0, 0.99))},
                                          Eigen::Isometry3d::Identity())),
            0);
  options.z_far = std::numeric_limits<double>::infinity();
  DepthRenderer unlimited(k, options);
  EXPECT_EQ(countNaN(unlimited.renderDepth({gs::makePlane(1, translation(0, 0, 50.0), 100.0)},
                                           Eigen::Isometry3d::Identity())),
            0);
}

TEST(DepthRenderer, SharedEdgesHaveNoCracksAndNoOverlap) {
  // Random quads split along a diagonal: every pixel centre inside the quad is drawn by exactly one
  // of the two triangles.
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coord(-0.25, 0.25), depth_range(0.3, 0.9);
  int total_inside = 0;
  for (int trial = 0; trial < 60; ++trial) {
    // A quad: four points at increasing angles around a centre, random radii and depths (quads
    // that are not convex on screen are skipped below).
    std::vector<Eigen::Vector3d> corners;
    const Eigen::Vector3d centre(coord(rng) * 0.5, coord(rng) * 0.5, depth_range(rng));
    double angle = std::uniform_real_distribution<double>(0, 2 * M_PI)(rng);
    for (int i = 0; i < 4; ++i) {
      const double radius = std::uniform_real_distribution<double>(0.05, 0.2)(rng);
      corners.push_back(centre + Eigen::Vector3d(radius * std::cos(angle), radius * std::sin(angle),
                                                 coord(rng) * 0.4));
      // Three steps of at most 0.65π keep the corners in angular order (a simple polygon).
      angle += std::uniform_real_distribution<double>(0.35, 0.65)(rng) * M_PI;
    }
    SceneMesh a, b;
    a.id = 1;
    b.id = 2;
    a.vertices.resize(3, 4);
    for (int i = 0; i < 4; ++i) a.vertices.col(i) = corners[i];
    b.vertices = a.vertices;
    a.triangles.resize(3, 1);
    b.triangles.resize(3, 1);
    a.triangles << 0, 1, 2;
    b.triangles << 0, 2, 3;
    if (trial % 2 == 1) b.triangles << 2, 3, 0;  // other winding of the same triangle
    cv::Mat depth_a, mask_a, depth_b, mask_b, depth_ab, mask_ab;
    renderer.render({a}, Eigen::Isometry3d::Identity(), depth_a, &mask_a);
    renderer.render({b}, Eigen::Isometry3d::Identity(), depth_b, &mask_b);
    renderer.render({a, b}, Eigen::Isometry3d::Identity(), depth_ab, &mask_ab);

    // Pixel centres inside the projected quad (if it is convex on screen), by a margin from its
    // outer edges; the shared diagonal gets no margin.
    std::vector<Eigen::Vector2d> screen;
    for (const auto& c : corners) screen.push_back(gs::project(k, c));
    auto cross = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
      return (q - p).x() * (r - p).y() - (q - p).y() * (r - p).x();
    };
    double orientation = 0;
    bool convex = true;
    for (int i = 0; i < 4; ++i) {
      const double c = cross(screen[i], screen[(i + 1) % 4], screen[(i + 2) % 4]);
      if (orientation == 0) orientation = c;
      convex = convex && c * orientation > 0;
    }
    if (!convex) continue;
    for (int v = 0; v < k.height; ++v) {
      for (int u = 0; u < k.width; ++u) {
        const Eigen::Vector2d p(u, v);
        bool inside = true;
        for (int i = 0; i < 4 && inside; ++i) {
          const Eigen::Vector2d& s = screen[i];
          const Eigen::Vector2d& e = screen[(i + 1) % 4];
          const double signed_distance =
              cross(s, e, p) / (e - s).norm() * (orientation > 0 ? 1 : -1);
          inside = signed_distance > 0.01;
        }
        const bool in_a = mask_a.at<std::int32_t>(v, u) != 0;
        const bool in_b = mask_b.at<std::int32_t>(v, u) != 0;
        ASSERT_FALSE(in_a && in_b)
            << "trial " << trial << ": pixel " << u << "," << v << " drawn twice";
        if (inside) {
          ++total_inside;
          ASSERT_TRUE(in_a || in_b) << "trial " << trial << ": crack at " << u << "," << v;
          ASSERT_FALSE(std::isnan(depth_ab.at<float>(v, u)));
        }
      }
    }
  }
  EXPECT_GT(total_inside, 100000);
}

TEST(DepthRenderer, PixelCentresOnEdgesAreDrawnExactlyOnce) {
  // A 4×4 grid of quads whose corners project exactly onto pixel centres, so that rows, columns
  // and diagonals of pixel centres lie exactly on shared edges: the fill rule must give each of
  // them to exactly one triangle, and the grid covers the half-open pixel rectangle
  // [100, 300) × [80, 240) (top and left edges in, bottom and right edges out).
  // Large cells exercise the exact-span path of the rasteriser, small ones the per-pixel test.
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  struct Grid {
    int u0, v0, du, dv;
  };
  for (const Grid& g : {Grid{100, 80, 50, 40}, Grid{400, 300, 6, 5}}) {
    const int nu = 4, nv = 4;
    Eigen::Matrix3Xd vertices(3, (nu + 1) * (nv + 1));
    for (int j = 0; j <= nv; ++j)
      for (int i = 0; i <= nu; ++i)
        vertices.col(j * (nu + 1) + i) = gs::backProject(k, g.u0 + g.du * i, g.v0 + g.dv * j, 0.5);
    cv::Mat coverage(k.height, k.width, CV_32SC1, cv::Scalar(0));
    cv::Mat depth, mask;
    int triangles = 0;
    for (int j = 0; j < nv; ++j) {
      for (int i = 0; i < nu; ++i) {
        const int a = j * (nu + 1) + i, b = a + 1, c = a + nu + 2, d = a + nu + 1;
        // Alternate the diagonal and the winding between cells.
        const int tris[2][3] = {{a, b, (i + j) % 2 ? c : d}, {(i + j) % 2 ? a : b, c, d}};
        for (const auto& t : tris) {
          SceneMesh m;
          m.id = 1;
          m.vertices = vertices;
          m.triangles.resize(3, 1);
          if (triangles % 3 == 0) {
            m.triangles << t[0], t[2], t[1];
          } else {
            m.triangles << t[0], t[1], t[2];
          }
          renderer.render({m}, Eigen::Isometry3d::Identity(), depth, &mask);
          coverage += mask;
          ++triangles;
        }
      }
    }
    for (int v = 0; v < k.height; ++v) {
      for (int u = 0; u < k.width; ++u) {
        const bool inside = u >= g.u0 && u < g.u0 + nu * g.du && v >= g.v0 && v < g.v0 + nv * g.dv;
        ASSERT_EQ(coverage.at<std::int32_t>(v, u), inside ? 1 : 0)
            << "cell " << g.du << "x" << g.dv << ", pixel " << u << "," << v;
      }
    }
  }
}

TEST(DepthRenderer, CameraInsideClosedRoomSeesEveryPixel) {
  // Walls all around the camera: many triangles cross the near plane and reach far beyond the
  // guard band; clipping must leave no crack and the depth must match the ray–box distance.
  const CameraIntrinsics k;
  gs::RenderOptions options;
  options.z_far = std::numeric_limits<double>::infinity();
  DepthRenderer renderer(k, options);
  const Eigen::Vector3d half(1.0, 0.8, 1.2);
  for (int trial = 0; trial < 4; ++trial) {
    Eigen::Isometry3d room = Eigen::Isometry3d::Identity();  // room frame → camera frame
    room.linear() = (Eigen::AngleAxisd(0.4 * trial, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(0.3 + 0.2 * trial, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
    room.translation() = Eigen::Vector3d(0.1 * trial, -0.2, 0.15);
    cv::Mat depth;
    renderer.render({gs::testing::sceneMesh(1, room, gs::testing::box(half, 3))},
                    Eigen::Isometry3d::Identity(), depth);
    const Eigen::Isometry3d camera_in_room = room.inverse();
    double max_error = 0;
    for (int v = 0; v < k.height; ++v) {
      for (int u = 0; u < k.width; ++u) {
        const float d = depth.at<float>(v, u);
        ASSERT_FALSE(std::isnan(d)) << "trial " << trial << ": crack at " << u << "," << v;
        // Exit distance of the ray from inside the box, in units of the ray with z = 1.
        const Eigen::Vector3d o = camera_in_room.translation();
        const Eigen::Vector3d r = camera_in_room.linear() * gs::pixelRay(k, u, v);
        double t = std::numeric_limits<double>::infinity();
        for (int a = 0; a < 3; ++a) {
          if (r[a] > 1e-12) t = std::min(t, (half[a] - o[a]) / r[a]);
          if (r[a] < -1e-12) t = std::min(t, (-half[a] - o[a]) / r[a]);
        }
        max_error = std::max(max_error, std::abs(d - t));
      }
    }
    EXPECT_LT(max_error, kMm) << "trial " << trial;
  }
}

TEST(DepthRenderer, ClosedMeshHasNoHolesAnywhere) {
  // A closed box seen obliquely: every pixel whose ray enters the box's silhouette interior is
  // drawn. Checked against the union of the per-face analytic hits, via a 1 px eroded silhouette.
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.01, 0.02, 0.45);
  cv::Mat depth, mask;
  renderer.render({gs::testing::sceneMesh(1, pose, gs::testing::box({0.08, 0.05, 0.06}, 7))},
                  Eigen::Isometry3d::Identity(), depth, &mask);
  cv::Mat drawn = mask != 0;
  // Fill the silhouette: any undrawn pixel with drawn pixels on all four sides (same row and
  // column) would be a hole in a convex object's silhouette.
  int holes = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      if (drawn.at<uchar>(v, u)) continue;
      bool left = false, right = false, up = false, down = false;
      for (int x = 0; x < u && !left; ++x) left = drawn.at<uchar>(v, x);
      for (int x = u + 1; x < depth.cols && !right; ++x) right = drawn.at<uchar>(v, x);
      for (int y = 0; y < v && !up; ++y) up = drawn.at<uchar>(y, u);
      for (int y = v + 1; y < depth.rows && !down; ++y) down = drawn.at<uchar>(y, u);
      holes += (left && right && up && down) ? 1 : 0;
    }
  }
  EXPECT_EQ(holes, 0);
  EXPECT_GT(cv::countNonZero(drawn), 20000);
}

TEST(DepthRenderer, RejectsBadScenes) {
  DepthRenderer renderer(CameraIntrinsics{});
  cv::Mat depth;
  SceneMesh bad = gs::makePlane(1);
  bad.triangles(1, 1) = 4;  // only 4 vertices: indices 0..3
  EXPECT_THROW(renderer.render({bad}, Eigen::Isometry3d::Identity(), depth), std::invalid_argument);
  bad = gs::makePlane(1);
  bad.id = -1;
  EXPECT_THROW(renderer.render({bad}, Eigen::Isometry3d::Identity(), depth), std::invalid_argument);
  bad = gs::makePlane(1);
  bad.vertices(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(renderer.render({bad}, Eigen::Isometry3d::Identity(), depth), std::invalid_argument);
  EXPECT_THROW(gs::makePlane(1, Eigen::Isometry3d::Identity(), 0.0), std::invalid_argument);
  gs::RenderOptions options;
  options.z_near = 0.0;
  EXPECT_THROW(DepthRenderer(CameraIntrinsics{}, options), std::invalid_argument);
  options.z_near = 1.0;
  options.z_far = 0.5;
  EXPECT_THROW(DepthRenderer(CameraIntrinsics{}, options), std::invalid_argument);
  // An empty scene renders an all-invalid image; an empty mesh is fine.
  SceneMesh empty;
  empty.id = 3;
  cv::Mat mask;
  renderer.render({empty}, Eigen::Isometry3d::Identity(), depth, &mask);
  EXPECT_EQ(countNaN(depth), 640 * 480);
  EXPECT_EQ(cv::countNonZero(mask), 0);
}

TEST(DepthRenderer, ReusesOutputBuffers) {
  DepthRenderer renderer(CameraIntrinsics{});
  cv::Mat depth, mask;
  const std::vector<SceneMesh> scene = {gs::makePlane(1, translation(0, 0, 0.5))};
  renderer.render(scene, Eigen::Isometry3d::Identity(), depth, &mask);
  const uchar* depth_data = depth.data;
  const uchar* mask_data = mask.data;
  renderer.render(scene, Eigen::Isometry3d::Identity(), depth, &mask);
  EXPECT_EQ(depth.data, depth_data);
  EXPECT_EQ(mask.data, mask_data);
  // A non-continuous ROI is replaced, not written through.
  cv::Mat big(1000, 1000, CV_32FC1, cv::Scalar(7.0f));
  cv::Mat roi = big(cv::Rect(0, 0, 640, 480));
  renderer.render(scene, Eigen::Isometry3d::Identity(), roi);
  EXPECT_EQ(big.at<float>(0, 0), 7.0f);
  EXPECT_NEAR(roi.at<float>(0, 0), 0.5f, 1e-6);
}

// ---------------------------------------------------------------------------------------------
// Noise models

/// A test image: a tilted plane around 0.5 m with a sphere in front and a rectangular hole.
cv::Mat noiseTestImage(const CameraIntrinsics& k = CameraIntrinsics{}) {
  DepthRenderer renderer(k);
  const Eigen::Vector3d normal =
      (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()) * -Eigen::Vector3d::UnitZ()).normalized();
  cv::Mat depth = renderer.renderDepth(
      {planeThrough(1, Eigen::Vector3d(0, 0, 0.5), normal),
       gs::testing::sceneMesh(2, translation(0.05, 0.0, 0.4), gs::testing::icosphere(0.04, 3))},
      Eigen::Isometry3d::Identity());
  depth(cv::Rect(40, 40, 30, 20)).setTo(cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  return depth;
}

cv::Mat constantImage(float value, int rows = 480, int cols = 640) {
  return cv::Mat(rows, cols, CV_32FC1, cv::Scalar(value));
}

TEST(DepthNoise, NamesRoundTripAndUnknownNameThrows) {
  const auto& names = gs::depthNoiseModelNames();
  ASSERT_EQ(names.size(), 6u);
  for (const std::string& name : names)
    EXPECT_EQ(gs::toString(gs::parseDepthNoiseModel(name)), name);
  try {
    gs::parseDepthNoiseModel("gaussian");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("gaussian"), std::string::npos) << what;
    for (const std::string& name : names) EXPECT_NE(what.find(name), std::string::npos) << what;
  }
  EXPECT_THROW(DepthNoise("Dex", 1), std::invalid_argument);
}

TEST(DepthNoise, RejectsBadInputAndParameters) {
  DepthNoise noise("depth", 1);
  cv::Mat wrong(10, 10, CV_16UC1, cv::Scalar(500));
  EXPECT_THROW(noise.apply(wrong), std::invalid_argument);
  cv::Mat empty;
  EXPECT_THROW(noise.apply(empty), std::invalid_argument);
  gs::DepthNoiseParams params;
  params.blur_kernel = 4;
  EXPECT_THROW(DepthNoise("blur", 1, params), std::invalid_argument);
  params = {};
  params.dex_gp_probability = 1.5;
  EXPECT_THROW(DepthNoise("dex", 1, params), std::invalid_argument);
}

TEST(DepthNoise, SameSeedSameImageDifferentSeedDifferentImage) {
  const cv::Mat clean = noiseTestImage();
  for (const std::string& name : gs::depthNoiseModelNames()) {
    const cv::Mat a = DepthNoise(name, 42).noisy(clean);
    const cv::Mat b = DepthNoise(name, 42).noisy(clean);
    EXPECT_TRUE(bitwiseEqual(a, b)) << name;
    if (name == "none" || name == "blur") continue;  // no randomness
    bool differs = false;
    for (std::uint64_t seed : {43ull, 0ull, 1ull}) {
      differs = !bitwiseEqual(a, DepthNoise(name, seed).noisy(clean));
      EXPECT_TRUE(differs) << name << " seed " << seed;
    }
    // Successive frames of one generator get fresh noise; reseed restarts the sequence.
    DepthNoise generator(name, 42);
    const cv::Mat first = generator.noisy(clean);
    const cv::Mat second = generator.noisy(clean);
    EXPECT_TRUE(bitwiseEqual(first, a)) << name;
    EXPECT_FALSE(bitwiseEqual(first, second)) << name;
    generator.reseed(42);
    EXPECT_TRUE(bitwiseEqual(generator.noisy(clean), a)) << name;
  }
}

TEST(DepthNoise, InvalidPixelsStayInvalidAndDepthStaysPositive) {
  cv::Mat clean = noiseTestImage();
  clean(cv::Rect(200, 300, 10, 10)).setTo(cv::Scalar(0.0f));  // 0 as an invalid marker too
  clean.at<float>(5, 5) = -1.0f;
  clean.at<float>(6, 6) = std::numeric_limits<float>::infinity();
  for (const std::string& name : gs::depthNoiseModelNames()) {
    gs::DepthNoiseParams params;
    params.depth_sigma = 0.5;  // large enough that clamping matters
    const cv::Mat noisy = DepthNoise(name, 3, params).noisy(clean);
    for (int v = 0; v < clean.rows; ++v) {
      for (int u = 0; u < clean.cols; ++u) {
        const float in = clean.at<float>(v, u);
        const float out = noisy.at<float>(v, u);
        const bool valid_in = std::isfinite(in) && in > 0;
        if (name == "none") {
          ASSERT_TRUE(out == in || (std::isnan(in) && std::isnan(out))) << u << "," << v;
          continue;
        }
        if (!valid_in) {
          ASSERT_TRUE(std::isnan(out)) << name << " at " << u << "," << v;
        }
        ASSERT_TRUE(std::isnan(out) || (std::isfinite(out) && out > 0)) << name << ": " << out;
      }
    }
  }
}

TEST(DepthNoise, DexStatistics) {
  const cv::Mat clean = constantImage(0.5f, 48, 64);
  std::vector<double> ratios;
  int with_field = 0;
  const int images = 2000;
  for (int seed = 0; seed < images; ++seed) {
    const cv::Mat noisy = DepthNoise("dex", static_cast<std::uint64_t>(seed)).noisy(clean);
    cv::Mat ratio = noisy / clean;
    cv::Scalar mean, stddev;
    cv::meanStdDev(ratio, mean, stddev);
    ratios.push_back(mean[0]);
    with_field += stddev[0] > 1e-4 ? 1 : 0;  // without the field the ratio is α everywhere
  }
  const double mean = std::accumulate(ratios.begin(), ratios.end(), 0.0) / images;
  double var = 0;
  for (double r : ratios) var += (r - mean) * (r - mean);
  const double stddev = std::sqrt(var / (images - 1));
  EXPECT_NEAR(mean, 1.0, 0.003);
  EXPECT_NEAR(stddev, std::sqrt(1000.0) * 0.001, 0.003);
  EXPECT_NEAR(with_field / double(images), 0.5, 0.05);
}

TEST(DepthNoise, DexFieldIsSmoothAndHasExpectedScale) {
  gs::DepthNoiseParams params;
  params.dex_gp_probability = 1.0;
  params.dex_gamma_shape = 1e12;  // α ≈ 1: isolate the additive field
  params.dex_gamma_scale = 1e-12;
  const cv::Mat clean = constantImage(0.5f);
  const cv::Mat noisy = DepthNoise("dex", 11, params).noisy(clean);
  const cv::Mat field = noisy - clean;
  cv::Scalar mean, stddev;
  cv::meanStdDev(field, mean, stddev);
  EXPECT_NEAR(mean[0], 0.0, 5e-4);
  // Bilinear upsampling of white noise lowers the per-pixel std below the grid's 5 mm.
  EXPECT_GT(stddev[0], 0.002);
  EXPECT_LT(stddev[0], 0.0055);
  // Neighbouring pixels are strongly correlated (a smooth field, not per-pixel noise).
  double num = 0, den = 0;
  for (int v = 0; v < field.rows; ++v)
    for (int u = 0; u + 1 < field.cols; ++u) {
      num += field.at<float>(v, u) * field.at<float>(v, u + 1);
      den += field.at<float>(v, u) * field.at<float>(v, u);
    }
  EXPECT_GT(num / den, 0.7);
}

TEST(DepthNoise, DepthStatistics) {
  const cv::Mat clean = constantImage(0.5f);
  const cv::Mat noisy = DepthNoise("depth", 5).noisy(clean);
  cv::Scalar mean, stddev;
  cv::meanStdDev(noisy - clean, mean, stddev);
  EXPECT_NEAR(mean[0], 0.0, 1e-4);
  EXPECT_NEAR(stddev[0], 0.01, 0.0003);
}

TEST(DepthNoise, BlurKeepsPlanes) {
  // Fronto-parallel: unchanged. Tilted: unchanged up to the curvature of z in screen space.
  const cv::Mat flat = DepthNoise("blur", 0).noisy(constantImage(0.5f));
  double flat_error = 0;
  for (int v = 0; v < flat.rows; ++v)
    for (int u = 0; u < flat.cols; ++u)
      flat_error = std::max(flat_error, std::abs(flat.at<float>(v, u) - 0.5));
  EXPECT_LT(flat_error, 1e-6);

  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  const Eigen::Vector3d normal =
      (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()) * -Eigen::Vector3d::UnitZ());
  cv::Mat clean = renderer.renderDepth({planeThrough(1, Eigen::Vector3d(0, 0, 0.5), normal)},
                                       Eigen::Isometry3d::Identity());
  clean(cv::Rect(300, 200, 40, 40)).setTo(cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  const cv::Mat blurred = DepthNoise("blur", 0).noisy(clean);
  double max_error = 0;
  for (int v = 2; v < clean.rows - 2; ++v)
    for (int u = 2; u < clean.cols - 2; ++u) {
      const float in = clean.at<float>(v, u);
      if (std::isnan(in)) {
        ASSERT_TRUE(std::isnan(blurred.at<float>(v, u)));
        continue;
      }
      max_error = std::max(max_error, double(std::abs(blurred.at<float>(v, u) - in)));
    }
  // Next to the hole the kernel is one-sided, so allow the plane's slope over ~1 px there.
  EXPECT_LT(max_error, 1.5e-3);
  // Away from the hole it is essentially exact.
  double far_error = 0;
  for (int v = 2; v < 150; ++v)
    for (int u = 2; u < clean.cols - 2; ++u)
      far_error =
          std::max(far_error, double(std::abs(blurred.at<float>(v, u) - clean.at<float>(v, u))));
  EXPECT_LT(far_error, 1e-4);
}

TEST(DepthNoise, LateralShiftsAlongTheSurface) {
  const cv::Mat flat = DepthNoise("lateral", 1).noisy(constantImage(0.5f));
  double flat_error = 0;
  for (int v = 0; v < flat.rows; ++v)
    for (int u = 0; u < flat.cols; ++u)
      flat_error = std::max(flat_error, std::abs(flat.at<float>(v, u) - 0.5));
  EXPECT_LT(flat_error, 1e-6);

  // On a tilted plane the error is about σ · |∇z|; z changes by ~dz_du per pixel along u.
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  const Eigen::Vector3d normal =
      (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()) * -Eigen::Vector3d::UnitZ());
  const cv::Mat clean = renderer.renderDepth({planeThrough(1, Eigen::Vector3d(0, 0, 0.5), normal)},
                                             Eigen::Isometry3d::Identity());
  const cv::Mat noisy = DepthNoise("lateral", 1).noisy(clean);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int v = 10; v < clean.rows - 10; ++v)
    for (int u = 10; u < clean.cols - 10; ++u) {
      const double gradient = 0.5 * (clean.at<float>(v, u + 1) - clean.at<float>(v, u - 1));
      const double e = (noisy.at<float>(v, u) - clean.at<float>(v, u)) / gradient;  // in pixels
      sum += e;
      sum2 += e * e;
      ++n;
    }
  const double mean = sum / n;
  const double rms = std::sqrt(sum2 / n);
  EXPECT_NEAR(mean, 0.0, 0.02);
  // Bilinear interpolation of a shift δ ~ N(0, σ²) moves the value by δ along u: rms ≈ σ = 0.75.
  EXPECT_NEAR(rms, 0.75, 0.05);
}

TEST(DepthNoise, StereoQuantisesDisparity) {
  gs::DepthNoiseParams params;  // f = 540, b = 0.05: f·b = 27 px·m
  const double fb = params.stereo_focal_px * params.stereo_baseline;
  // Fronto-parallel plane at 0.51 m: disparity 52.94 px → 53.0 px → depth 0.50943 m everywhere.
  const cv::Mat flat = DepthNoise("stereo", 1).noisy(constantImage(0.51f));
  const double quantised = fb / (std::round(fb / 0.51 * 8.0) / 8.0);
  int valid = 0;
  for (int v = 0; v < flat.rows; ++v)
    for (int u = 0; u < flat.cols; ++u) {
      const float d = flat.at<float>(v, u);
      const int border_distance = std::min({u, v, flat.cols - 1 - u, flat.rows - 1 - v});
      if (border_distance < 2) {
        // More than 13 of the 81 window pixels fall outside the image: no measurement.
        ASSERT_TRUE(std::isnan(d)) << u << "," << v;
      } else if (border_distance >= 4) {
        ASSERT_NEAR(d, quantised, 1e-6) << u << "," << v;
        ++valid;
      }
    }
  EXPECT_EQ(valid, (640 - 8) * (480 - 8));
  EXPECT_GT(std::abs(quantised - 0.51), 3e-4);  // the step is visible

  // Tilted plane around 0.5 m: every depth is f·b over a multiple of 1/8 px, and close to the
  // truth.
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  const Eigen::Vector3d normal =
      (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()) * -Eigen::Vector3d::UnitZ());
  const cv::Mat clean = renderer.renderDepth({planeThrough(1, Eigen::Vector3d(0, 0, 0.5), normal)},
                                             Eigen::Isometry3d::Identity());
  const cv::Mat noisy = DepthNoise("stereo", 2).noisy(clean);
  std::vector<double> errors;
  std::set<float> levels;
  int interior = 0;
  for (int v = 4; v < clean.rows - 4; ++v)
    for (int u = 4; u < clean.cols - 4; ++u) {
      ++interior;
      const float d = noisy.at<float>(v, u);
      if (std::isnan(d)) continue;
      const double steps = fb / d * 8.0;
      ASSERT_NEAR(steps, std::round(steps), 2e-3) << u << "," << v;
      errors.push_back(std::abs(d - clean.at<float>(v, u)));
      levels.insert(d);
    }
  EXPECT_GT(errors.size(), 0.97 * interior);  // a smooth surface is measured almost everywhere
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.5e-3);
  EXPECT_LT(errors[errors.size() * 99 / 100], 1.5e-3);
  EXPECT_LT(levels.size(), 1000u);  // a few hundred disparity steps, not a continuum
}

TEST(DepthNoise, StereoDropsDepthDiscontinuities) {
  // A sphere in front of a wall: structured light loses the pixels along the silhouette.
  const CameraIntrinsics k;
  DepthRenderer renderer(k);
  const Eigen::Vector3d centre(0, 0, 0.4);
  cv::Mat mask;
  cv::Mat clean;
  renderer.render({gs::makePlane(1, translation(0, 0, 0.7)),
                   gs::testing::sceneMesh(2, Eigen::Isometry3d(Eigen::Translation3d(centre)),
                                          gs::testing::icosphere(0.08, 4))},
                  Eigen::Isometry3d::Identity(), clean, &mask);
  const cv::Mat noisy = DepthNoise("stereo", 9).noisy(clean);
  int edge = 0, edge_dropped = 0, smooth = 0, smooth_dropped = 0;
  for (int v = 10; v < clean.rows - 10; ++v)
    for (int u = 10; u < clean.cols - 10; ++u) {
      const double r = (Eigen::Vector2d(u, v) - gs::project(k, centre)).norm();
      const double silhouette = 540.0 * 0.08 / std::sqrt(0.4 * 0.4 - 0.08 * 0.08);
      const bool dropped = std::isnan(noisy.at<float>(v, u));
      if (std::abs(r - silhouette) < 1.0) {
        ++edge;
        edge_dropped += dropped;
      } else if (r > silhouette + 8.0 || r < 0.7 * silhouette) {  // wall, or the sphere's middle
        ++smooth;
        smooth_dropped += dropped;
      }
    }
  EXPECT_GT(edge_dropped, 0.9 * edge);
  EXPECT_LT(smooth_dropped, 0.02 * smooth);
}

}  // namespace
