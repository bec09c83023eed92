// Ground-truth grasp maps against hand-computed values (docs/planar.md "Ground-truth maps").
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "graspldm_ros/planar/grasp_maps.h"
#include "../support/planar_rect.h"

namespace planar = graspldm_ros::planar;
using planar::GraspMaps;
using planar::PlanarGrasp;
using planar::QualityMap;

namespace {

constexpr double kPi = 3.14159265358979323846;

using graspldm_ros::test_support::rect;

planar::GraspMapConfig config(QualityMap map, int bins = 1) {
  planar::GraspMapConfig c;
  c.map = map;
  c.bins = bins;
  return c;
}

// The rectangle of the single-rectangle tests: centre (50, 40), closing axis along +x, width 60
// (x̂ = (col − 50) / 30), jaw 30 (ŷ = (row − 40) / 15).
const PlanarGrasp kOne = rect(50, 40, 0.0, 60, 30);

}  // namespace

TEST(GraspMaps, CentreValueIsOneForEveryMap) {
  for (QualityMap map : {QualityMap::kBinary, QualityMap::kSoft, QualityMap::kStrong}) {
    const GraspMaps m = planar::computeGraspMaps(80, 100, {kOne}, config(map));
    EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 0, 40, 50), 1.0f) << planar::qualityMapName(map);
    EXPECT_FLOAT_EQ(m.at(GraspMaps::kCos, 0, 40, 50), 1.0f);
    EXPECT_FLOAT_EQ(m.at(GraspMaps::kSin, 0, 40, 50), 0.0f);
    EXPECT_FLOAT_EQ(m.at(GraspMaps::kWidth, 0, 40, 50), 60.0f / 150.0f);
  }
}

TEST(GraspMaps, BinaryIsTheCentreThirdAtFullJaw) {
  const GraspMaps m = planar::computeGraspMaps(80, 100, {kOne}, config(QualityMap::kBinary));
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 0, 40, 59), 1.0f);  // x̂ = 0.3
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 0, 40, 61), 0.0f);  // x̂ = 0.367
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 0, 40, 41), 1.0f);  // x̂ = −0.3
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 0, 40, 39), 0.0f);
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 0, 55, 50), 1.0f);  // ŷ = 1: the jaw edge, closed
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 0, 56, 50), 0.0f);
  // W is written on the support only; elsewhere the background (W = 0, cos 2θ = 1).
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kWidth, 0, 40, 61), 0.0f);
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kCos, 0, 5, 5), 1.0f);
  // 21 columns (x̂ = −1/3 … 1/3, closed) × 31 rows (ŷ = −1 … 1).
  EXPECT_EQ(cv::countNonZero(m.channel(GraspMaps::kQuality, 0)), 21 * 31);
}

TEST(GraspMaps, SoftDecaysOverTheRectangleWithTheCentreFloor) {
  const GraspMaps m = planar::computeGraspMaps(80, 100, {kOne}, config(QualityMap::kSoft));
  // x̂ = 0.5, ŷ = 0.4: outside the centre third, the Gaussian with σ = 2.
  EXPECT_NEAR(m.at(GraspMaps::kQuality, 0, 46, 65), std::exp(-(0.25 + 0.16) / 2.0), 1e-6);
  // x̂ = 0.9, ŷ = 0.
  EXPECT_NEAR(m.at(GraspMaps::kQuality, 0, 40, 77), std::exp(-0.81 / 2.0), 1e-6);
  // x̂ = 8/30, ŷ = 0.4: the Gaussian (0.891) is below the floor.
  const double xn = 8.0 / 30.0;
  ASSERT_LT(std::exp(-(xn * xn + 0.16) / 2.0), 0.9);
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 0, 46, 58), 0.9f);
  // The whole rectangle: 61 × 31 pixel centres, all written with cos / sin / W.
  EXPECT_EQ(cv::countNonZero(m.channel(GraspMaps::kQuality, 0)), 61 * 31);
  EXPECT_EQ(cv::countNonZero(m.channel(GraspMaps::kWidth, 0)), 61 * 31);
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 0, 40, 81), 0.0f);  // x̂ = 1.03
}

TEST(GraspMaps, StrongIsTheGaussianMaskedByTheCentreThird) {
  const GraspMaps m = planar::computeGraspMaps(80, 100, {kOne}, config(QualityMap::kStrong));
  const double xn = 8.0 / 30.0;
  EXPECT_NEAR(m.at(GraspMaps::kQuality, 0, 46, 58), std::exp(-(xn * xn + 0.16) / 0.5), 1e-6);
  EXPECT_NEAR(m.at(GraspMaps::kQuality, 0, 55, 50), std::exp(-1.0 / 0.5), 1e-6);
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 0, 40, 61), 0.0f);
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kWidth, 0, 40, 61), 0.0f);
  EXPECT_EQ(cv::countNonZero(m.channel(GraspMaps::kQuality, 0)), 21 * 31);
}

TEST(GraspMaps, SigmaSelectsTheDecay) {
  // x̂ = 0.2, ŷ = 0.6.
  const double r2 = 0.04 + 0.36;
  for (double sigma : {2.0, 1.0, 0.5, 0.25, 3.7}) {
    for (QualityMap map : {QualityMap::kSoft, QualityMap::kStrong}) {
      auto c = config(map);
      c.sigma = sigma;
      const GraspMaps m = planar::computeGraspMaps(80, 100, {kOne}, c);
      double expected = std::exp(-r2 / sigma);
      if (map == QualityMap::kSoft) expected = std::max(expected, 0.9);
      EXPECT_NEAR(m.at(GraspMaps::kQuality, 0, 49, 56), expected, 1e-6) << sigma;
    }
  }
  EXPECT_DOUBLE_EQ(config(QualityMap::kSoft).effectiveSigma(), 2.0);
  EXPECT_DOUBLE_EQ(config(QualityMap::kStrong).effectiveSigma(), 0.5);
  auto bad = config(QualityMap::kSoft);
  bad.sigma = 0.0;
  EXPECT_THROW(bad.validate(), planar::GraspMapConfigError);
  bad = config(QualityMap::kSoft, 0);
  EXPECT_THROW(planar::computeGraspMaps(10, 10, {}, bad), planar::GraspMapConfigError);
}

TEST(GraspMaps, RectanglesInDifferentBinsDoNotMix) {
  // θ = 0 → bin 0; θ = −π/2 (θ' = π/2) → bin 1 of 3; both over the centre.
  const PlanarGrasp across = rect(50, 40, -kPi / 2.0, 40, 20);
  const GraspMaps m =
      planar::computeGraspMaps(80, 100, {kOne, across}, config(QualityMap::kBinary, 3));
  ASSERT_EQ(m.channels(), 12);
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kWidth, 0, 40, 50), 60.0f / 150.0f);
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kWidth, 1, 40, 50), 40.0f / 150.0f);
  EXPECT_NEAR(m.at(GraspMaps::kCos, 1, 40, 50), -1.0f, 1e-6);
  EXPECT_EQ(cv::countNonZero(m.channel(GraspMaps::kQuality, 0)), 21 * 31);
  // The vertical one: centre third of 40 along rows (|row − 40| ≤ 6.67), jaw 20 along columns.
  EXPECT_EQ(cv::countNonZero(m.channel(GraspMaps::kQuality, 1)), 13 * 21);
  EXPECT_EQ(cv::countNonZero(m.channel(GraspMaps::kQuality, 2)), 0);
  EXPECT_EQ(cv::countNonZero(m.channel(GraspMaps::kWidth, 2)), 0);
}

TEST(GraspMaps, SameBinOverlapTakesMaxQualityAndTheSmallerWidth) {
  // Same bin (θ = 0 and 20° for N = 1), the wider one with a larger Q at the probed pixel.
  const PlanarGrasp narrow = rect(56, 40, 20.0 * kPi / 180.0, 40, 20);
  for (bool narrow_first : {true, false}) {
    std::vector<PlanarGrasp> grasps = narrow_first ? std::vector<PlanarGrasp>{narrow, kOne}
                                                   : std::vector<PlanarGrasp>{kOne, narrow};
    const GraspMaps m = planar::computeGraspMaps(80, 100, grasps, config(QualityMap::kSoft));
    // Pixel (50, 40): x̂ = 0 in the wide one (Q = 1); in the narrow one off centre.
    EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 0, 40, 50), 1.0f);
    EXPECT_FLOAT_EQ(m.at(GraspMaps::kWidth, 0, 40, 50), 40.0f / 150.0f);
    EXPECT_NEAR(m.at(GraspMaps::kCos, 0, 40, 50), std::cos(40.0 * kPi / 180.0), 1e-6);
    EXPECT_NEAR(m.at(GraspMaps::kSin, 0, 40, 50), std::sin(40.0 * kPi / 180.0), 1e-6);
    // Covered by the wide one only: its values.
    EXPECT_FLOAT_EQ(m.at(GraspMaps::kWidth, 0, 40, 22), 60.0f / 150.0f);
    EXPECT_FLOAT_EQ(m.at(GraspMaps::kCos, 0, 40, 22), 1.0f);
  }
}

TEST(GraspMaps, AngleWrapsAtPlusMinusHalfPi) {
  const double eps = 1e-3;
  EXPECT_EQ(planar::angleBin(kPi / 2.0 - eps, 3), 1);
  EXPECT_EQ(planar::angleBin(-kPi / 2.0 + eps, 3), 1);
  EXPECT_EQ(planar::angleBin(0.0, 3), 0);
  EXPECT_EQ(planar::angleBin(-1e-9, 3), 2);
  EXPECT_EQ(planar::angleBin(kPi, 3), 0);
  EXPECT_EQ(planar::angleBin(1.0, 1), 0);
  const GraspMaps m = planar::computeGraspMaps(
      80, 100, {rect(30, 40, kPi / 2.0 - eps, 30, 10), rect(70, 40, -kPi / 2.0 + eps, 30, 10)},
      config(QualityMap::kBinary, 3));
  for (int col : {30, 70}) {
    EXPECT_FLOAT_EQ(m.at(GraspMaps::kQuality, 1, 40, col), 1.0f);
    EXPECT_NEAR(m.at(GraspMaps::kCos, 1, 40, col), -1.0f, 1e-5);
    EXPECT_NEAR(std::abs(m.at(GraspMaps::kSin, 1, 40, col)), 0.0f, 3e-3);
  }
  EXPECT_EQ(cv::countNonZero(m.channel(GraspMaps::kQuality, 0)), 0);
  EXPECT_EQ(cv::countNonZero(m.channel(GraspMaps::kQuality, 2)), 0);
}

TEST(GraspMaps, WidthIsNormalisedAndClamped) {
  auto c = config(QualityMap::kBinary);
  c.max_width_px = 50.0;
  const GraspMaps m = planar::computeGraspMaps(80, 100, {kOne, rect(20, 10, 0, 20, 6)}, c);
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kWidth, 0, 40, 50), 1.0f);  // 60 / 50 clamped
  EXPECT_FLOAT_EQ(m.at(GraspMaps::kWidth, 0, 10, 20), 0.4f);
}

TEST(GraspMaps, ChannelsAreOneContiguousQuantityMajorBuffer) {
  GraspMaps m(8, 10, 3);
  ASSERT_EQ(m.data().size(), 12u * 8 * 10);
  const cv::Mat w1 = m.channel(GraspMaps::kWidth, 1);
  EXPECT_EQ(reinterpret_cast<const float*>(w1.data), m.data().data() + (3 * 3 + 1) * 80);
  EXPECT_EQ(w1.type(), CV_32F);
  m.at(GraspMaps::kSin, 2, 7, 9) = 0.5f;
  EXPECT_FLOAT_EQ(m.data()[(2 * 3 + 2) * 80 + 7 * 10 + 9], 0.5f);
  // Rectangles off the image are clipped, degenerate ones skipped.
  const GraspMaps e = planar::computeGraspMaps(
      8, 10, {rect(-50, -50, 0, 10, 10), rect(5, 4, 0, 0, 3)}, config(QualityMap::kSoft));
  EXPECT_EQ(cv::countNonZero(e.channel(GraspMaps::kQuality, 0)), 0);
}

TEST(GraspMaps, YamlConfig) {
  const auto c = planar::GraspMapConfig::fromYamlString(
      "map: strong\nsigma: 0.25\nbins: 3\nmax_width_px: 100\n");
  EXPECT_EQ(c.map, QualityMap::kStrong);
  EXPECT_DOUBLE_EQ(c.effectiveSigma(), 0.25);
  EXPECT_EQ(c.bins, 3);
  EXPECT_DOUBLE_EQ(c.max_width_px, 100.0);
  EXPECT_DOUBLE_EQ(planar::GraspMapConfig::fromYamlString("map: soft\n").effectiveSigma(), 2.0);
  auto message = [](const std::string& yaml) {
    try {
      planar::GraspMapConfig::fromYamlString(yaml);
    } catch (const planar::GraspMapConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message("map: gaussian\n").find("binary, soft or strong"), std::string::npos);
  EXPECT_NE(message("sigmaa: 1\n").find("sigma"), std::string::npos);
  EXPECT_NE(message("bins: 0\n").find("bins"), std::string::npos);
  EXPECT_NE(message("sigma: -1\n").find("sigma"), std::string::npos);
}
