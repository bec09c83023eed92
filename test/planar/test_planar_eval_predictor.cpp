// The two non-learned planar predictors on images whose answer is known: a box of known size and
// orientation on a slightly tilted table for the geometric one, clusters of labelled successes
// for the oracle.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "graspldm_ros/planar/planar_dataset.h"
#include "graspldm_ros/planar/planar_predictor.h"

namespace {

using namespace graspldm_ros::planar;

constexpr double kPi = 3.14159265358979323846;

/// A 320 × 320 depth image of a tilted table 0.5 m away with a `length` × `breadth` px box
/// of height 3 cm centred at (cx, cy), its long side along `angle`.
cv::Mat boxImage(double cx, double cy, double angle, double length, double breadth,
                 double height = 0.03) {
  cv::Mat depth(320, 320, CV_32F);
  const double c = std::cos(angle), s = std::sin(angle);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const double table = 0.5 + 2e-5 * u - 3e-5 * v;
      const double a = (u - cx) * c + (v - cy) * s, b = -(u - cx) * s + (v - cy) * c;
      const bool inside = std::abs(a) < length / 2 && std::abs(b) < breadth / 2;
      depth.at<float>(v, u) = static_cast<float>(inside ? table - height : table);
    }
  return depth;
}

TEST(GeometricPredictor, ClosesAcrossTheNarrowSideOfABox) {
  const double long_axis = 30.0 * kPi / 180.0;
  GeometricOptions options;
  options.margin_px = 6.0;
  const auto grasps = geometricGrasps(boxImage(150.0, 170.0, long_axis, 60.0, 24.0), options);
  ASSERT_EQ(grasps.size(), 12u);
  const PlanarGrasp& top = grasps.front();
  EXPECT_NEAR(top.x, 150.0, 1.0);
  EXPECT_NEAR(top.y, 170.0, 1.0);
  // The closing axis is the minor axis, across the 24 px side.
  EXPECT_LT(angleDistance(top.angle, long_axis + kPi / 2), 3.0 * kPi / 180.0) << top.angle;
  EXPECT_NEAR(top.width, 24.0 + 6.0, 2.0);
  EXPECT_DOUBLE_EQ(top.jaw, 0.5 * top.width);
  // Narrowest first, scores falling; the candidate closing along the long side spans it (the
  // widest ones are near the diagonal).
  int along = 0;
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    if (i > 0) {
      EXPECT_LE(grasps[i - 1].width, grasps[i].width);
      EXPECT_GE(grasps[i - 1].score, grasps[i].score);
    }
    if (angleDistance(grasps[i].angle, long_axis) < 3.0 * kPi / 180.0) {
      ++along;
      EXPECT_NEAR(grasps[i].width, 60.0 + 6.0, 2.0);
    }
  }
  EXPECT_EQ(along, 1);
}

TEST(GeometricPredictor, DropsOpeningsAboveTheLimitAndFindsNothingOnAnEmptyTable) {
  GeometricOptions options;
  options.max_width_px = 40.0;
  const auto grasps = geometricGrasps(boxImage(160.0, 160.0, 0.0, 60.0, 24.0), options);
  ASSERT_FALSE(grasps.empty());
  for (const auto& g : grasps) EXPECT_LE(g.width, 40.0);
  EXPECT_LT(grasps.size(), 12u);
  // A box lower than min_height is table.
  EXPECT_TRUE(geometricGrasps(boxImage(160.0, 160.0, 0.0, 60.0, 24.0, 0.003)).empty());
}

TEST(GeometricPredictor, IgnoresTheMaskAndMissingDepth) {
  PlanarScene scene;
  scene.depth = boxImage(100.0, 200.0, 1.0, 50.0, 20.0);
  // Missing readings (NaN, 0) on the table and in the border do not move the result.
  for (int i = 0; i < 320; i += 7) {
    scene.depth.at<float>(i, 3) = std::numeric_limits<float>::quiet_NaN();
    scene.depth.at<float>(5, i) = 0.0f;
  }
  scene.mask = cv::Mat(320, 320, CV_8U, cv::Scalar(0));
  const GeometricPredictor predictor;
  const auto without_mask = predictor.predict(scene);
  scene.mask.setTo(1);
  const auto with_mask = predictor.predict(scene);
  ASSERT_FALSE(without_mask.empty());
  ASSERT_EQ(with_mask.size(), without_mask.size());
  EXPECT_DOUBLE_EQ(with_mask.front().x, without_mask.front().x);
  EXPECT_NEAR(without_mask.front().x, 100.0, 1.0);
  EXPECT_NEAR(without_mask.front().y, 200.0, 1.0);
}

TEST(GeometricPredictor, KeepsTheLargestRegionOnly) {
  cv::Mat depth = boxImage(100.0, 100.0, 0.0, 40.0, 20.0);
  // A 3 × 3 speck far away (a noise blob) would pull the PCA box towards it.
  for (int v = 250; v < 253; ++v)
    for (int u = 250; u < 253; ++u) depth.at<float>(v, u) -= 0.03f;
  const cv::Mat object = objectPixels(depth);
  EXPECT_EQ(object.at<unsigned char>(251, 251), 0);
  EXPECT_EQ(object.at<unsigned char>(100, 100), 255);
  const auto grasps = geometricGrasps(depth);
  ASSERT_FALSE(grasps.empty());
  EXPECT_NEAR(grasps.front().x, 100.0, 1.0);
  EXPECT_NEAR(grasps.front().y, 100.0, 1.0);
}

TEST(Oracle, PicksTheMiddleOfTheWidestSuccessRegion) {
  std::vector<PlanarGrasp> successes;
  auto add = [&](double x, double y, double angle) {
    PlanarGrasp g;
    g.x = x, g.y = y, g.angle = angle, g.width = 30.0, g.jaw = 10.0;
    successes.push_back(g);
  };
  add(200.0, 200.0, 0.0);  // isolated
  // A row of five 2 px apart at similar angles: within 4 px the middle one has 4 neighbours,
  // the ends 2.
  for (int i = -2; i <= 2; ++i) add(100.0 + 2.0 * i, 80.0, 0.05 * i);
  add(100.0, 80.0, 1.2);  // same centre, another angle: not a neighbour
  const auto ranked = rankSuccesses(successes);
  ASSERT_EQ(ranked.size(), successes.size());
  EXPECT_DOUBLE_EQ(ranked.front().x, 100.0);
  EXPECT_DOUBLE_EQ(ranked.front().y, 80.0);
  EXPECT_DOUBLE_EQ(ranked.front().angle, 0.0);
  EXPECT_DOUBLE_EQ(ranked.front().score, 1.0);
  EXPECT_LT(ranked.back().score, ranked.front().score);

  PlanarScene scene;
  scene.successes = successes;
  const OraclePredictor oracle;
  EXPECT_EQ(oracle.name(), "oracle");
  EXPECT_DOUBLE_EQ(oracle.predict(scene).front().x, 100.0);
  scene.successes.clear();
  EXPECT_TRUE(oracle.predict(scene).empty());
}

TEST(PlanarPredictor, MakesTheNamedOnes) {
  EXPECT_EQ(makePlanarPredictor("oracle")->name(), "oracle");
  EXPECT_EQ(makePlanarPredictor("geometric")->name(), "geometric");
  EXPECT_THROW(makePlanarPredictor("ggcnn"), std::invalid_argument);
}

}  // namespace
