// The stored image's camera: pixel <-> world, crop / resize intrinsics, the rectangle <-> top-down
// grasp conversion (angle, width, height rule).
#include <cmath>

#include <gtest/gtest.h>

#include "graspldm_ros/planar/planar_view.h"

namespace planar = graspldm_ros::planar;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// A 320 x 320 view straight above (0.15, 0.15), 0.5 m up, after a crop and a resize.
planar::PlanarView storedView() {
  planar::PlanarView camera;
  camera.camera_from_world = planar::topDownCameraFromWorld(Eigen::Vector3d(0.15, 0.15, 0.0), 0.5);
  return camera.cropped(100, 50, 384, 384, 320, 320);
}

/// Depth of a flat table at z = 0 seen by `view`, with a box top at `top_z` over a square.
cv::Mat flatDepth(const planar::PlanarView& view, double top_z, int lo, int hi) {
  cv::Mat depth(view.intrinsics.height, view.intrinsics.width, CV_32FC1);
  for (int r = 0; r < depth.rows; ++r) {
    for (int c = 0; c < depth.cols; ++c) {
      const bool on_box = r >= lo && r < hi && c >= lo && c < hi;
      const auto p = view.pixelOnPlane(c, r, on_box ? top_z : 0.0);
      depth.at<float>(r, c) = static_cast<float>(view.depthOf(*p));
    }
  }
  return depth;
}

}  // namespace

TEST(PlanarView, PixelWorldRoundTripAtTheTable) {
  const planar::PlanarView view = storedView();
  for (double u : {0.0, 37.5, 160.0, 319.0}) {
    for (double v : {0.0, 201.25, 319.0}) {
      const auto p = view.pixelOnPlane(u, v, 0.0);
      ASSERT_TRUE(p);
      EXPECT_NEAR(p->z(), 0.0, 1e-9);
      const Eigen::Vector2d back = view.worldToPixel(*p);
      EXPECT_NEAR(back.x(), u, 1e-6);
      EXPECT_NEAR(back.y(), v, 1e-6);
      const Eigen::Vector3d again = view.pixelToWorld(u, v, view.depthOf(*p));
      EXPECT_LT((again - *p).norm(), 1e-3);
    }
  }
}

TEST(PlanarView, CropAndResizeMovePixelCentres) {
  planar::PlanarView camera;
  camera.camera_from_world = planar::topDownCameraFromWorld(Eigen::Vector3d(0.15, 0.15, 0.0), 0.5);
  const planar::PlanarView stored = camera.cropped(100, 50, 384, 384, 320, 320);
  EXPECT_EQ(stored.intrinsics.width, 320);
  EXPECT_NEAR(stored.intrinsics.fx, 540.0 * 320.0 / 384.0, 1e-9);
  const Eigen::Vector3d point(0.2, 0.1, 0.03);
  const Eigen::Vector2d full = camera.worldToPixel(point);
  const Eigen::Vector2d mine = stored.worldToPixel(point);
  const double s = 320.0 / 384.0;
  EXPECT_NEAR(mine.x(), (full.x() - 100 + 0.5) * s - 0.5, 1e-9);
  EXPECT_NEAR(mine.y(), (full.y() - 50 + 0.5) * s - 0.5, 1e-9);
}

TEST(PlanarView, ImageXMapsToTheCameraXAxis) {
  const planar::PlanarView view = storedView();
  const cv::Mat depth = flatDepth(view, 0.0, 0, 0);
  planar::PlanarGrasp g;
  g.x = 160;
  g.y = 160;
  g.angle = 0.0;
  g.width = 60;
  const planar::TopDownGrasp t = planar::toTopDown(g, depth, view, 0.1034);
  ASSERT_TRUE(t.valid) << t.problem;
  const Eigen::Vector3d camera_x = view.worldFromCamera().linear().col(0);
  EXPECT_NEAR(t.grasp.pose.linear().col(0).dot(camera_x), 1.0, 1e-9);
  EXPECT_NEAR(t.grasp.pose.linear().col(2).z(), -1.0, 1e-12);  // approach straight down
  // 90 deg in the image (towards +row) is the camera's y axis.
  g.angle = kPi / 2.0;
  const planar::TopDownGrasp t90 = planar::toTopDown(g, depth, view, 0.1034);
  EXPECT_NEAR(t90.grasp.pose.linear().col(0).dot(view.worldFromCamera().linear().col(1)), 1.0,
              1e-9);
  // θ and θ + π: the same TCP, the closing axis reversed (the same two-finger grasp).
  g.angle = 0.3;
  const planar::TopDownGrasp a = planar::toTopDown(g, depth, view, 0.1034);
  g.angle = 0.3 + kPi;
  const planar::TopDownGrasp b = planar::toTopDown(g, depth, view, 0.1034);
  EXPECT_LT((a.tcp - b.tcp).norm(), 1e-12);
  EXPECT_NEAR(a.grasp.pose.linear().col(0).dot(b.grasp.pose.linear().col(0)), -1.0, 1e-9);
  EXPECT_NEAR(a.grasp.width, b.grasp.width, 1e-12);
  // Back to a rectangle: the same one, angle canonical.
  const planar::PlanarGrasp back = planar::fromTopDown(b.grasp, view, 0.1034, 0.02);
  EXPECT_NEAR(back.x, 160, 1e-6);
  EXPECT_NEAR(back.y, 160, 1e-6);
  EXPECT_NEAR(planar::angleDistance(back.angle, 0.3), 0.0, 1e-6);
  EXPECT_NEAR(back.width, 60, 1e-6);
}

TEST(PlanarView, GraspDepthStopsAboveTheGrippersHand) {
  const planar::PlanarView view = storedView();
  // A tall object: its top 10 cm up, so the 3 cm grasp depth applies in full...
  const cv::Mat depth = flatDepth(view, 0.10, 100, 220);
  const planar::GraspHeightRule rule;
  EXPECT_NEAR(planar::graspTcpHeight(depth, 160, 160, view, rule), 0.07, 1e-5);
  // ... unless the gripper's hand would meet the top first: the WidowX's is 27.6 mm above its
  // TCP, so its TCP stops 22.6 mm below the top (5 mm of room); the Panda's goes 3 cm deep.
  const auto widowx = graspldm_ros::core::GripperModel::load("widowx", GRASPLDM_URDF_DIR);
  const auto panda = graspldm_ros::core::GripperModel::load("panda", GRASPLDM_URDF_DIR);
  EXPECT_NEAR(planar::maxGraspDepth(widowx), 0.0226, 1e-4);
  EXPECT_NEAR(planar::graspTcpHeight(depth, 160, 160, view, planar::forGripper(rule, widowx)),
              0.10 - planar::maxGraspDepth(widowx), 1e-5);
  EXPECT_NEAR(planar::graspTcpHeight(depth, 160, 160, view, planar::forGripper(rule, panda)), 0.07,
              1e-5);
}

TEST(PlanarView, WidthAndHeightRule) {
  const planar::PlanarView view = storedView();
  // A box top 5 cm up over the middle of the image.
  const cv::Mat depth = flatDepth(view, 0.05, 100, 220);
  planar::GraspHeightRule rule;
  rule.grasp_depth = 0.02;
  rule.min_tcp_height = 0.012;
  planar::PlanarGrasp g;
  g.x = 160;
  g.y = 160;
  g.width = 90;
  const planar::TopDownGrasp on_box = planar::toTopDown(g, depth, view, 0.1034, rule);
  ASSERT_TRUE(on_box.valid);
  EXPECT_NEAR(on_box.surface_z, 0.05, 1e-5);
  EXPECT_NEAR(on_box.tcp.z(), 0.03, 1e-5);
  // Opening in m = px · distance / fx at the TCP: 0.47 m from the camera.
  EXPECT_NEAR(on_box.tcp_distance, 0.47, 1e-5);
  EXPECT_NEAR(on_box.grasp.width, 90 * 0.47 / view.intrinsics.fx, 1e-6);  // float depth
  EXPECT_NEAR(planar::metresToPixels(view, on_box.grasp.width, on_box.tcp_distance), 90, 1e-9);
  // The base sits tcp_depth above the TCP.
  EXPECT_NEAR(on_box.grasp.pose.translation().z(), 0.03 + 0.1034, 1e-6);
  // Over the bare table the floor applies.
  g.x = 20;
  g.y = 20;
  const planar::TopDownGrasp on_table = planar::toTopDown(g, depth, view, 0.1034, rule);
  EXPECT_NEAR(on_table.tcp.z(), 0.012, 1e-9);
  // No depth at all: still the floor (the ray meets the table); NaN rectangles are invalid.
  cv::Mat empty(320, 320, CV_32FC1, cv::Scalar(std::nanf("")));
  EXPECT_NEAR(planar::graspTcpHeight(empty, 160, 160, view, rule), 0.012, 1e-12);
  g.width = std::nan("");
  EXPECT_FALSE(planar::toTopDown(g, depth, view, 0.1034, rule).valid);
  // The median ignores invalid pixels and one outlier.
  cv::Mat spotty = depth.clone();
  spotty.at<float>(160, 160) = std::nanf("");
  spotty.at<float>(160, 161) = 0.1f;
  EXPECT_NEAR(planar::medianDepth(spotty, 160, 160, 5), depth.at<float>(160, 160), 1e-4);
}
