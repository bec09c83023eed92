// The rectangle metric against hand-computed cases, and IoU-Avg as the integral of the accuracy
// curve (docs/planar.md "Metrics").
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "graspldm_ros/planar/rectangle_metric.h"
#include "../support/planar_rect.h"

namespace planar = graspldm_ros::planar;
using planar::PlanarGrasp;

namespace {

constexpr double kPi = 3.14159265358979323846;
double deg(double d) { return d * kPi / 180.0; }

using graspldm_ros::test_support::rect;

// The metric as a plain IoU: the annotation's own jaw kept.
planar::RectangleMetricConfig keepJaw() {
  planar::RectangleMetricConfig c;
  c.jaw_fraction = 0.0;
  return c;
}

// Bound on |pixel count − area| of a region whose boundary lies on the edges of `rects`: only
// pixels whose square meets the boundary can be miscounted, each by at most 1, and a segment of
// length L meets at most 2 (√2 L + 3) closed unit squares.
double countErrorBound(const std::vector<PlanarGrasp>& rects) {
  double e = 0.0;
  for (const auto& g : rects)
    e += 2.0 * (2.0 * (std::sqrt(2.0) * g.width + 3.0) + 2.0 * (std::sqrt(2.0) * g.jaw + 3.0));
  return e;
}

// Bound on |pixel IoU − exact IoU| given exact areas I ≤ U and count errors ≤ e each.
double iouErrorBound(double inter, double uni, double e) {
  const double iou = inter / uni;
  return (e + iou * e) / (uni - e);
}

}  // namespace

TEST(RectangleMetric, IdenticalRectanglesHaveIouOne) {
  EXPECT_DOUBLE_EQ(planar::rectangleIou(rect(50, 40, 0, 40, 20), rect(50, 40, 0, 40, 20)), 1.0);
  const PlanarGrasp r = rect(100.3, 80.7, deg(37), 55.5, 21.2);
  EXPECT_DOUBLE_EQ(planar::rectangleIou(r, r), 1.0);
  EXPECT_NEAR(planar::exactRectangleIou(r, r), 1.0, 1e-4);
  EXPECT_DOUBLE_EQ(planar::bestIou(r, {r}, keepJaw()), 1.0);
}

TEST(RectangleMetric, AxisAlignedRectangleCoversWidthTimesJawPixels) {
  // x in [30, 70), y in [30, 50): 40 × 20 pixel centres.
  const PlanarGrasp r = rect(50, 40, 0, 40, 20);
  int n = 0;
  for (int row = 0; row < 100; ++row)
    for (int col = 0; col < 100; ++col) n += planar::containsPixel(r, col, row);
  EXPECT_EQ(n, 800);
  EXPECT_TRUE(planar::containsPixel(r, 30, 30));
  EXPECT_FALSE(planar::containsPixel(r, 70, 40));
  EXPECT_FALSE(planar::containsPixel(r, 50, 50));
}

TEST(RectangleMetric, HalfWidthShiftAlongClosingAxisGivesOneThird) {
  // Axis-aligned with integer bounds: the counts are exact, I = 400, U = 1200.
  EXPECT_DOUBLE_EQ(planar::rectangleIou(rect(50, 40, 0, 40, 20), rect(70, 40, 0, 40, 20)),
                   1.0 / 3.0);
  // Rotated: within the rasterisation bound of the exact 1/3.
  const double a = deg(37);
  const PlanarGrasp p = rect(300.2, 290.6, a, 400, 200);
  const PlanarGrasp q = rect(p.x + 200 * std::cos(a), p.y + 200 * std::sin(a), a, 400, 200);
  EXPECT_NEAR(planar::exactRectangleIou(p, q), 1.0 / 3.0, 1e-4);
  const double bound = iouErrorBound(40000, 120000, countErrorBound({p, q}));
  EXPECT_LT(bound, 0.1);
  const double iou = planar::rectangleIou(p, q);
  EXPECT_NEAR(iou, 1.0 / 3.0, bound);
  // In practice the edge errors cancel far below the bound.
  EXPECT_NEAR(iou, 1.0 / 3.0, 2e-3);
}

TEST(RectangleMetric, RotatedOverlapMatchesExactPolygonIou) {
  const PlanarGrasp p = rect(250, 260, deg(10), 300, 150);
  const PlanarGrasp q = rect(270, 250, deg(35), 280, 160);
  const double exact = planar::exactRectangleIou(p, q);
  EXPECT_GT(exact, 0.3);
  EXPECT_LT(exact, 0.9);
  EXPECT_NEAR(planar::rectangleIou(p, q), exact, 5e-3);
}

TEST(RectangleMetric, AngleToleranceGatesTheIou) {
  const PlanarGrasp annotated = rect(160, 160, deg(10), 60, 30);
  const PlanarGrasp at29 = rect(160, 160, deg(39), 60, 30);
  const PlanarGrasp at31 = rect(160, 160, deg(41), 60, 30);
  const auto config = keepJaw();
  // 31° apart: not a match, whatever the overlap.
  EXPECT_GT(planar::rectangleIou(at31, annotated), 0.5);
  EXPECT_EQ(planar::bestIou(at31, {annotated}, config), 0.0);
  EXPECT_FALSE(planar::isCorrect(at31, {annotated}, 0.25, config));
  // 29° apart: decided by the IoU.
  const double iou29 = planar::rectangleIou(at29, annotated);
  EXPECT_GT(iou29, 0.5);
  EXPECT_LT(iou29, 0.75);
  EXPECT_DOUBLE_EQ(planar::bestIou(at29, {annotated}, config), iou29);
  EXPECT_TRUE(planar::isCorrect(at29, {annotated}, 0.5, config));
  EXPECT_FALSE(planar::isCorrect(at29, {annotated}, 0.75, config));
  // The best of several: the compatible one, not the larger-overlap incompatible one.
  const PlanarGrasp shifted = rect(175, 160, deg(39), 60, 30);
  EXPECT_DOUBLE_EQ(planar::bestIou(shifted, {at31, at29}, config),
                   planar::rectangleIou(shifted, at29));
}

TEST(RectangleMetric, AngleWrapsModuloPi) {
  const PlanarGrasp annotated = rect(160, 160, deg(89), 60, 30);
  const PlanarGrasp predicted = rect(160, 160, deg(-89), 60, 30);
  EXPECT_NEAR(planar::angleDistance(predicted.angle, annotated.angle), deg(2), 1e-12);
  const double iou = planar::bestIou(predicted, {annotated}, keepJaw());
  EXPECT_GT(iou, 0.9);
  EXPECT_TRUE(planar::isCorrect(predicted, {annotated}, 0.75, keepJaw()));
  // θ and θ + π are the same rectangle (centre off the grid: no pixel centre exactly on an edge).
  EXPECT_DOUBLE_EQ(planar::rectangleIou(rect(160.3, 160.6, deg(30), 60, 30),
                                        rect(160.3, 160.6, deg(210), 60, 30)),
                   1.0);
}

TEST(RectangleMetric, PredictionJawIsHalfItsOpeningByDefault) {
  const PlanarGrasp annotated = rect(160, 160, 0, 60, 30);
  PlanarGrasp predicted = rect(160, 160, 0, 60, 90);  // the network's jaw is ignored
  const planar::RectangleMetricConfig half;
  EXPECT_DOUBLE_EQ(planar::withTestJaw(predicted, half).jaw, 30.0);
  EXPECT_DOUBLE_EQ(planar::bestIou(predicted, {annotated}, half), 1.0);
  // Kept: 60 × 90 against 60 × 30 → 1800 / 5400.
  EXPECT_DOUBLE_EQ(planar::bestIou(predicted, {annotated}, keepJaw()), 1.0 / 3.0);
  planar::RectangleMetricConfig bad;
  bad.jaw_fraction = -1.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = {};
  bad.thresholds = {1.5};
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  EXPECT_NO_THROW(half.validate());
}

TEST(RectangleMetric, TopPredictionIsTheHighestScore) {
  const PlanarGrasp annotated = rect(160, 160, 0, 60, 30);
  PlanarGrasp good = rect(160, 160, 0, 60, 30), bad = rect(40, 40, 0, 60, 30);
  good.score = 0.4;
  bad.score = 0.9;
  EXPECT_EQ(planar::topPredictionIou({good, bad}, {annotated}), 0.0);
  good.score = 0.95;
  EXPECT_DOUBLE_EQ(planar::topPredictionIou({good, bad}, {annotated}), 1.0);
  EXPECT_EQ(planar::topPredictionIou({}, {annotated}), 0.0);
  EXPECT_EQ(planar::topPredictionIou({good}, {}), 0.0);
  EXPECT_EQ(planar::rectangleIou(good, bad), 0.0);
}

TEST(RectangleMetric, AccuracyTableCountsIouAboveEachThreshold) {
  const auto acc = planar::summariseAccuracy({0.0, 0.25, 0.3, 0.6, 0.8});
  ASSERT_EQ(acc.accuracy.size(), 4u);
  EXPECT_EQ(acc.images, 5);
  EXPECT_DOUBLE_EQ(acc.accuracy[0], 3.0 / 5.0);  // > 0.25: strictly above
  EXPECT_DOUBLE_EQ(acc.accuracy[1], 2.0 / 5.0);
  EXPECT_DOUBLE_EQ(acc.accuracy[2], 2.0 / 5.0);
  EXPECT_DOUBLE_EQ(acc.accuracy[3], 1.0 / 5.0);
  EXPECT_DOUBLE_EQ(acc.mean_iou, 1.95 / 5.0);
  EXPECT_EQ(planar::summariseAccuracy({}).mean_iou, 0.0);
}

// IoU-Avg (the mean best IoU) is the integral of accuracy(t) over [0, 1]: E[X] = ∫ P(X > t) dt.
TEST(RectangleMetric, MeanIouIsTheIntegralOfTheAccuracyCurve) {
  std::vector<double> ious;
  unsigned state = 12345u;
  for (int i = 0; i < 500; ++i) {
    state = state * 1664525u + 1013904223u;
    const double u = (state >> 8) / 16777216.0;
    ious.push_back(i % 7 == 0 ? 0.0 : u * u);  // a skewed set with a mass at 0 (no match)
  }
  const double mean = planar::summariseAccuracy(ious).mean_iou;
  const int n = 2000;
  double integral = 0.0;
  for (int k = 0; k < n; ++k) {
    const double t0 = static_cast<double>(k) / n, t1 = static_cast<double>(k + 1) / n;
    integral += 0.5 * (planar::accuracyAt(ious, t0) + planar::accuracyAt(ious, t1)) / n;
  }
  // Each image's step is smeared over one grid cell by the trapezoid: error ≤ 1 / (2n).
  EXPECT_NEAR(integral, mean, 0.5 / n);
}

// A set of images whose accuracy curve passes through GG-CNN2's binary-map row of the paper's
// Table II (93.98 / 92.33 / 79.61 / 30.21 at 0.25 / 0.30 / 0.50 / 0.75), flat below 0.25 and
// linear to 0 at 1: its IoU-Avg is ≈ 0.63, close to the tabled 62.46, while the mean of the four
// accuracies is 74.0.
TEST(RectangleMetric, TableTwoAccuraciesImplyTheTabledIouAvg) {
  const std::vector<double> t = {0.0, 0.25, 0.30, 0.50, 0.75, 1.0};
  const std::vector<double> s = {0.9398, 0.9398, 0.9233, 0.7961, 0.3021, 0.0};
  std::vector<double> ious;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double u = (i + 0.5) / n;  // survival level: the IoU where S(IoU) = u
    double iou = 0.0;
    for (std::size_t k = 1; k < t.size(); ++k) {
      if (u <= s[k - 1] && u >= s[k] && s[k - 1] > s[k]) {
        iou = t[k - 1] + (t[k] - t[k - 1]) * (s[k - 1] - u) / (s[k - 1] - s[k]);
        break;
      }
    }
    ious.push_back(iou);
  }
  const auto acc = planar::summariseAccuracy(ious);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(acc.accuracy[k], s[k + 1], 2e-4);
  EXPECT_NEAR(acc.mean_iou, 0.6285, 2e-3);
  EXPECT_NEAR(acc.mean_iou, 0.6246, 0.01);
}
