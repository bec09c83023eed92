// The planar networks: parameter counts against counts computed here from each architecture's
// layer list (not from torch), output shapes, MACs, post-processing of maps into rectangles,
// depth normalisation and the config files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "graspldm_ros/planar/grasp_maps.h"
#include "graspldm_ros/planar/planar_network.h"
#include "planar/planar_network_impl.h"

namespace {

using namespace graspldm_ros::planar;
constexpr double kPi = 3.14159265358979323846;

// ---- the layer lists ----
std::int64_t conv(std::int64_t in, std::int64_t out, std::int64_t k, bool bias = true) {
  return in * out * k * k + (bias ? out : 0);
}
std::int64_t tconv(std::int64_t in, std::int64_t out, std::int64_t k) {
  return in * out * k * k + out;
}
std::int64_t bn(std::int64_t c) { return 2 * c; }  // weight and bias (running stats are buffers)

std::int64_t ggcnn2Params(int w, int bins) {
  return conv(1, w, 11) + 3 * conv(w, w, 5) + conv(w, 2 * w, 5) + conv(2 * w, 2 * w, 5) +
         conv(2 * w, w, 3) + conv(w, w, 3) + conv(w, 4 * bins, 1);
}

std::int64_t grconvnetParams(int c, int bins) {
  const std::int64_t residual = 2 * conv(4 * c, 4 * c, 3) + 2 * bn(4 * c);
  return conv(1, c, 9) + bn(c) + conv(c, 2 * c, 4) + bn(2 * c) + conv(2 * c, 4 * c, 4) + bn(4 * c) +
         5 * residual + tconv(4 * c, 2 * c, 4) + bn(2 * c) + tconv(2 * c, c, 4) + bn(c) +
         tconv(c, c, 9) + conv(c, 4 * bins, 2);
}

std::int64_t unetParams(int w, int levels, int bins) {
  auto dc = [](std::int64_t in, std::int64_t out) {
    return conv(in, out, 3, false) + bn(out) + conv(out, out, 3, false) + bn(out);
  };
  std::int64_t n = dc(1, w);
  for (int l = 1; l <= levels; ++l) n += dc(std::int64_t(w) << (l - 1), std::int64_t(w) << l);
  for (int l = levels - 1; l >= 0; --l)
    n += tconv(std::int64_t(w) << (l + 1), std::int64_t(w) << l, 2) +
         dc(std::int64_t(w) << (l + 1), std::int64_t(w) << l);
  return n + conv(w, 4 * bins, 1);
}

PlanarNetworkConfig net(PlanarArchitecture a, int bins, int width = 0) {
  PlanarNetworkConfig c;
  c.architecture = a;
  c.bins = bins;
  c.width = width;
  return c;
}

TEST(PlanarNetwork, ParameterCountsMatchTheLayerLists) {
  // GG-CNN2 with one bin is the published 66 676.
  EXPECT_EQ(ggcnn2Params(16, 1), 66676);
  for (int bins : {1, 3}) {
    EXPECT_EQ(parameterCount(net(PlanarArchitecture::kGgcnn2, bins)), ggcnn2Params(16, bins));
    EXPECT_EQ(parameterCount(net(PlanarArchitecture::kGrConvNet, bins)), grconvnetParams(32, bins));
    EXPECT_EQ(parameterCount(net(PlanarArchitecture::kUnet, bins)), unetParams(16, 4, bins));
  }
  EXPECT_EQ(parameterCount(net(PlanarArchitecture::kGgcnn2, 3, 8)), ggcnn2Params(8, 3));
  auto u = net(PlanarArchitecture::kUnet, 3, 8);
  u.unet_levels = 3;
  EXPECT_EQ(parameterCount(u), unetParams(8, 3, 3));
  // GR-ConvNet depth only: ~1.9 M.
  EXPECT_NEAR(static_cast<double>(grconvnetParams(32, 1)), 1.9e6, 0.05e6);
}

TEST(PlanarNetwork, OutputsFourMapsPerBinAtTheInputSize) {
  torch::manual_seed(0);
  for (auto a :
       {PlanarArchitecture::kGgcnn2, PlanarArchitecture::kGrConvNet, PlanarArchitecture::kUnet}) {
    for (int bins : {1, 3}) {
      for (int side : {64, 96}) {
        auto network = graspldm_ros::planar::detail::buildNetwork(net(a, bins, 8));
        network->eval();
        torch::NoGradGuard no_grad;
        const torch::Tensor out = network->forward(torch::randn({2, 1, side, side}));
        EXPECT_EQ(out.sizes().vec(), (std::vector<std::int64_t>{2, 4 * bins, side, side}))
            << architectureName(a) << " bins " << bins << " side " << side;
      }
    }
  }
}

TEST(PlanarNetwork, MacsOfGgcnn2AreTheConvolutionsAtTheirResolutions) {
  const std::int64_t s = 320, h = s / 2, q = s / 4, w = 16;
  auto c = [](std::int64_t in, std::int64_t out, std::int64_t k, std::int64_t side) {
    return in * out * k * k * side * side;
  };
  const std::int64_t expected = c(1, w, 11, s) + c(w, w, 5, s) + 2 * c(w, w, 5, h) +
                                c(w, 2 * w, 5, q) + c(2 * w, 2 * w, 5, q) + c(2 * w, w, 3, h) +
                                c(w, w, 3, s) + c(w, 12, 1, s);
  EXPECT_EQ(forwardMacs(net(PlanarArchitecture::kGgcnn2, 3), 320), expected);
}

TEST(PlanarNetwork, MapsOfOneRectangleGiveItBack) {
  PlanarGrasp g;
  g.x = 40;
  g.y = 30;
  g.angle = 70.0 * kPi / 180.0;  // bin 1 of 3
  g.width = 36;
  g.jaw = 12;
  GraspMapConfig mc;
  mc.map = QualityMap::kStrong;
  mc.bins = 3;
  mc.max_width_px = 100;
  const GraspMaps maps = computeGraspMaps(64, 80, {g}, mc);
  PlanarPostprocessConfig pc;
  pc.smooth_sigma = 0.0;
  pc.min_quality = 0.0;  // not the background
  const auto grasps = mapsToGrasps(maps, mc.max_width_px, pc);
  ASSERT_EQ(grasps.size(), 1u);  // one peak: the centre, the rest of the map is 0
  EXPECT_DOUBLE_EQ(grasps[0].x, 40.0);
  EXPECT_DOUBLE_EQ(grasps[0].y, 30.0);
  EXPECT_NEAR(angleDistance(grasps[0].angle, g.angle), 0.0, 1e-5);
  EXPECT_NEAR(grasps[0].width, 36.0, 1e-4);
  EXPECT_NEAR(grasps[0].jaw, 18.0, 1e-4);  // half the opening
  EXPECT_NEAR(grasps[0].score, 1.0, 1e-6);
}

TEST(PlanarNetwork, PeaksAreRankedAndKeptApart) {
  GraspMaps maps(40, 40, 1);
  auto q = maps.channel(GraspMaps::kQuality, 0);
  q.at<float>(10, 10) = 0.5f;
  q.at<float>(10, 12) = 0.4f;  // within min_distance of the first: not a peak
  q.at<float>(30, 25) = 0.9f;
  q.at<float>(38, 2) = 2.0f;  // within min_distance of the border: not a peak
  maps.channel(GraspMaps::kWidth, 0).setTo(0.2f);
  PlanarPostprocessConfig pc;
  pc.smooth_sigma = 0.0;
  pc.min_distance_px = 4;
  pc.min_quality = 0.0;
  const auto grasps = mapsToGrasps(maps, 150.0, pc);
  ASSERT_EQ(grasps.size(), 2u);
  EXPECT_EQ(grasps[0].x, 25);
  EXPECT_EQ(grasps[0].y, 30);
  EXPECT_EQ(grasps[1].x, 10);
  EXPECT_NEAR(grasps[0].width, 30.0, 1e-4);
  EXPECT_NEAR(grasps[0].angle, 0.0, 1e-9);  // background cos 1, sin 0
}

TEST(PlanarNetwork, ScaledGraspsMapPixelCentres) {
  PlanarGrasp g;
  g.x = -0.5 + 10;  // the left edge of pixel 10 in a 320 image ...
  g.y = 159.5;
  g.width = 40;
  const auto s = scaleGrasps({g}, 0.5, 0.5);
  EXPECT_DOUBLE_EQ(s[0].x, 4.5);  // ... is the left edge of pixel 5 at 160
  EXPECT_DOUBLE_EQ(s[0].y, 79.5);
  EXPECT_DOUBLE_EQ(s[0].width, 20.0);
}

TEST(PlanarNetwork, DepthIsFilledCentredAndClipped) {
  cv::Mat d(8, 8, CV_32F, cv::Scalar(0.5f));
  d.at<float>(1, 1) = std::nanf("");
  d.at<float>(2, 2) = 0.0f;
  d.at<float>(3, 3) = 5.0f;  // 4.5 m off: clipped
  const cv::Mat n = normaliseDepth(d, 4);
  ASSERT_EQ(n.rows, 4);
  ASSERT_EQ(n.cols, 4);
  double lo, hi;
  cv::minMaxLoc(n, &lo, &hi);
  EXPECT_LE(hi, 1.0);
  EXPECT_GE(lo, -1.0);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_TRUE(std::isfinite(n.at<float>(r, c)));
  const cv::Mat flat = normaliseDepth(cv::Mat(8, 8, CV_32F, cv::Scalar(0.7f)), 0);
  EXPECT_NEAR(cv::norm(flat), 0.0, 1e-6);
}

TEST(PlanarNetwork, ShippedConfigsLoadAndRoundTrip) {
  const std::string dir = std::string(GRASPLDM_PACKAGE_DIR) + "/config/tools/";
  const std::vector<std::pair<std::string, PlanarArchitecture>> files = {
      {"planar_ggcnn2.yaml", PlanarArchitecture::kGgcnn2},
      {"planar_grconvnet.yaml", PlanarArchitecture::kGrConvNet},
      {"planar_unet.yaml", PlanarArchitecture::kUnet}};
  for (const auto& [file, arch] : files) {
    const PlanarModelConfig c = PlanarModelConfig::fromYaml(dir + file);
    EXPECT_EQ(c.network.architecture, arch) << file;
    const PlanarModelConfig back = PlanarModelConfig::fromYamlString(c.toYaml());
    EXPECT_EQ(back.toYaml(), c.toYaml()) << file;
  }
  EXPECT_EQ(PlanarModelConfig::fromYaml(dir + "planar_grconvnet.yaml")
                .training.effectiveLoss(PlanarArchitecture::kGrConvNet),
            "smooth_l1");
}

TEST(PlanarNetwork, BadConfigsNameTheKey) {
  auto message = [](const std::string& yaml) {
    try {
      PlanarModelConfig::fromYamlString(yaml);
    } catch (const PlanarNetworkError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message("network: {architecture: resnet}").find("architecture"), std::string::npos);
  EXPECT_NE(message("network: {bins: 3}\nmaps: {bins: 1}").find("bins"), std::string::npos);
  EXPECT_NE(message("training: {epoch: 3}").find("epochs"), std::string::npos);  // did you mean
  EXPECT_NE(message("network: {architecture: unet, input_size: 100}").find("input_size"),
            std::string::npos);
  EXPECT_NE(message("training: {loss: l3}").find("loss"), std::string::npos);
}

TEST(PlanarNetwork, PredictorIsDeterministicForASeedAndStaysInTheImage) {
  PlanarModelConfig c;
  c.network = net(PlanarArchitecture::kGgcnn2, 3, 8);
  c.network.input_size = 96;
  c.prediction.num_grasps = 3;
  cv::Mat depth(120, 120, CV_32F, cv::Scalar(0.5f));
  depth(cv::Rect(40, 50, 30, 20)).setTo(0.45f);
  const NetworkPredictor a(c, 7), b(c, 7), other(c, 8);
  GraspMaps maps(1, 1, 1);
  const auto ga = a.predictDepth(depth, &maps);
  const auto gb = b.predictDepth(depth);
  ASSERT_EQ(ga.size(), 3u);
  ASSERT_EQ(gb.size(), ga.size());
  EXPECT_EQ(maps.rows(), 120);
  EXPECT_EQ(maps.bins(), 3);
  for (std::size_t i = 0; i < ga.size(); ++i) {
    EXPECT_EQ(ga[i].x, gb[i].x);
    EXPECT_EQ(ga[i].angle, gb[i].angle);
    EXPECT_GE(ga[i].x, -0.5);
    EXPECT_LE(ga[i].x, 119.5);
    if (i > 0) {
      EXPECT_LE(ga[i].score, ga[i - 1].score);
    }
  }
  const auto go = other.predictDepth(depth);
  ASSERT_FALSE(go.empty());
  EXPECT_FALSE(go[0].x == ga[0].x && go[0].y == ga[0].y && go[0].score == ga[0].score);
  const cv::Mat fig = predictionMapsFigure(depth, maps, ga);
  EXPECT_EQ(fig.cols, 4 * 240);
  EXPECT_EQ(fig.rows, 240);
}

}  // namespace
