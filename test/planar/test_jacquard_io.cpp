// Jacquard files: a round trip through a small sample in Jacquard's layout that the test writes
// itself, the reader's errors, and resampling to a square size.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "graspldm_ros/planar/jacquard_io.h"
#include "../support/planar_rect.h"

namespace fs = std::filesystem;
namespace planar = graspldm_ros::planar;
using planar::PlanarGrasp;

namespace {

constexpr double kPi = 3.14159265358979323846;

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "test_jacquard_XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

using graspldm_ros::test_support::rect;

planar::JacquardSample sample(int size, int seed) {
  planar::JacquardSample s;
  s.depth = cv::Mat(size, size, CV_32FC1);
  cv::RNG rng(1000 + seed);  // its own generator: the same depth on every call
  rng.fill(s.depth, cv::RNG::UNIFORM, 0.5, 1.5);
  for (int i = 0; i < 5; ++i) {
    s.grasps.push_back(rect(100.123456 + 37.1 * i + seed, 512.987654 - 11.3 * i,
                            (-89.5 + 41.37 * i) * kPi / 180.0, 40.25 + i, 10.0 + 10 * (i % 3)));
  }
  return s;
}

}  // namespace

TEST(JacquardIo, RoundTripThroughTheJacquardLayout) {
  TempDir tmp;
  const fs::path root = tmp.path() / "Jacquard_Dataset_0";
  // Two objects, scenes 10, 2 and 0: the scan orders them by folder, then numerically.
  std::vector<std::pair<std::string, std::string>> written = {
      {"b3c1", "10_b3c1"}, {"a7f2", "2_a7f2"}, {"b3c1", "2_b3c1"}, {"a7f2", "0_a7f2"}};
  int seed = 0;
  for (const auto& [object, prefix] : written) {
    planar::JacquardSample s = sample(64, seed++);
    if (prefix == "2_a7f2") s.mask = cv::Mat(64, 64, CV_8UC1, cv::Scalar(255));
    planar::writeJacquardScene(root / object, prefix, s);
  }
  // Not a scene: a depth without grasps, and another file.
  planar::writeJacquardDepth(root / "a7f2" / "3_a7f2_perfect_depth.tiff", sample(8, 0).depth);
  std::ofstream(root / "a7f2" / "notes.txt") << "x\n";

  const auto scenes = planar::scanJacquard(tmp.path());
  ASSERT_EQ(scenes.size(), 4u);
  EXPECT_EQ(scenes[0].prefix, "0_a7f2");
  EXPECT_EQ(scenes[1].prefix, "2_a7f2");
  EXPECT_EQ(scenes[2].prefix, "2_b3c1");
  EXPECT_EQ(scenes[3].prefix, "10_b3c1");
  EXPECT_EQ(scenes[0].object_id, "a7f2");
  EXPECT_TRUE(scenes[1].has_mask);
  EXPECT_FALSE(scenes[0].has_mask);
  EXPECT_EQ(scenes[3].depthPath(), root / "b3c1" / "10_b3c1_perfect_depth.tiff");

  for (const auto& scene : scenes) {
    int k = 0;
    while (written[k].second != scene.prefix) ++k;
    const planar::JacquardSample expected = sample(64, k);
    const planar::JacquardSample got = planar::readJacquardScene(scene);
    ASSERT_EQ(got.depth.type(), CV_32FC1);
    EXPECT_EQ(cv::norm(got.depth, expected.depth, cv::NORM_INF), 0.0) << scene.prefix;
    ASSERT_EQ(got.grasps.size(), expected.grasps.size());
    for (std::size_t i = 0; i < got.grasps.size(); ++i) {
      const PlanarGrasp &a = got.grasps[i], &e = expected.grasps[i];
      EXPECT_NEAR(a.x, e.x, 1e-4);
      EXPECT_NEAR(a.y, e.y, 1e-4);
      EXPECT_NEAR(a.width, e.width, 1e-4);
      EXPECT_NEAR(a.jaw, e.jaw, 1e-4);
      EXPECT_NEAR(planar::angleDistance(a.angle, e.angle) * 180.0 / kPi, 0.0, 1e-4);
      EXPECT_GE(a.angle, -kPi / 2.0);
      EXPECT_LT(a.angle, kPi / 2.0);
    }
    EXPECT_EQ(got.mask.empty(), !scene.has_mask);
  }
}

TEST(JacquardIo, ReadsJacquardLinesInDegrees) {
  const auto g = planar::parseJacquardGrasps(
      "512.035;443.257;-67.5;46.0;20.0\n\n 10 ; 20 ; 90 ; 30 ; 10\r\n", "g.txt");
  ASSERT_EQ(g.size(), 2u);
  EXPECT_DOUBLE_EQ(g[0].x, 512.035);
  EXPECT_DOUBLE_EQ(g[0].y, 443.257);
  EXPECT_NEAR(g[0].angle, -67.5 * kPi / 180.0, 1e-12);
  EXPECT_DOUBLE_EQ(g[0].width, 46.0);
  EXPECT_DOUBLE_EQ(g[0].jaw, 20.0);
  EXPECT_NEAR(g[1].angle, -kPi / 2.0, 1e-12);  // 90° is the canonical −90°
}

TEST(JacquardIo, MalformedLinesNameTheFileAndLine) {
  auto message = [](const std::string& text) {
    try {
      planar::parseJacquardGrasps(text, "scene_grasps.txt");
    } catch (const planar::JacquardError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message("1;2;3;4;5\n1;2;3;4\n").find("scene_grasps.txt:2: expected 5 fields"),
            std::string::npos);
  EXPECT_NE(message("1;2;3;4;5\n\n1;2;abc;4;5\n").find("scene_grasps.txt:3: theta"),
            std::string::npos);
  EXPECT_NE(message("1;2;3;4;5;\n").find(":1: expected 5 fields"), std::string::npos);
  EXPECT_NE(message("1;2;3;0;5\n").find(":1: the opening w"), std::string::npos);
  EXPECT_NE(message("1;2;3;4;nan\n").find(":1: h is not a finite"), std::string::npos);
  EXPECT_NE(message("1;2;3;4;5x\n").find(":1: h is not a finite"), std::string::npos);
  TempDir tmp;
  EXPECT_THROW(planar::readJacquardGrasps(tmp.path() / "missing.txt"), planar::JacquardError);
  EXPECT_THROW(planar::readJacquardDepth(tmp.path() / "missing.tiff"), planar::JacquardError);
  EXPECT_THROW(planar::scanJacquard(tmp.path() / "missing"), planar::JacquardError);
  // An 8-bit TIFF is not a Jacquard depth.
  cv::imwrite((tmp.path() / "u8.tiff").string(), cv::Mat(4, 4, CV_8UC1, cv::Scalar(3)));
  EXPECT_THROW(planar::readJacquardDepth(tmp.path() / "u8.tiff"), planar::JacquardError);
  EXPECT_THROW(planar::writeJacquardDepth(tmp.path() / "x.tiff", cv::Mat(4, 4, CV_8UC1)),
               planar::JacquardError);
}

TEST(JacquardIo, ResamplesToASquareSizePixelCentreToPixelCentre) {
  // A 1024² depth: table at 1.0 m, a 320 × 160 block at 0.9 m with its centre at (511.5, 399.5).
  planar::JacquardSample s;
  s.depth = cv::Mat(1024, 1024, CV_32FC1, cv::Scalar(1.0f));
  s.depth(cv::Rect(352, 320, 320, 160)).setTo(0.9f);
  s.mask = cv::Mat(1024, 1024, CV_8UC1, cv::Scalar(0));
  s.mask(cv::Rect(352, 320, 320, 160)).setTo(255);
  s.grasps = {rect(511.5, 399.5, 0.3, 320, 64)};
  const auto r = planar::resampleSquare(s, 320);
  ASSERT_EQ(r.depth.size(), cv::Size(320, 320));
  ASSERT_EQ(r.grasps.size(), 1u);
  const double k = 320.0 / 1024.0;
  EXPECT_NEAR(r.grasps[0].x, 512 * k - 0.5, 1e-9);  // 159.5
  EXPECT_NEAR(r.grasps[0].y, 400 * k - 0.5, 1e-9);  // 124.5
  EXPECT_DOUBLE_EQ(r.grasps[0].width, 100.0);
  EXPECT_DOUBLE_EQ(r.grasps[0].jaw, 20.0);
  EXPECT_DOUBLE_EQ(r.grasps[0].angle, 0.3);
  // The block is [110, 210) × [100, 150) at the new scale, its centre (159.5, 124.5).
  EXPECT_FLOAT_EQ(r.depth.at<float>(124, 159), 0.9f);
  EXPECT_FLOAT_EQ(r.depth.at<float>(124, 105), 1.0f);
  EXPECT_EQ(r.mask.at<unsigned char>(124, 159), 255);
  EXPECT_EQ(r.mask.at<unsigned char>(90, 159), 0);
  // Area averaging mixes the block's edge (x = 352 → 110 exactly: no mix there; y = 480 → 150).
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(r.depth, &lo, &hi);
  EXPECT_FLOAT_EQ(static_cast<float>(lo), 0.9f);
  EXPECT_FLOAT_EQ(static_cast<float>(hi), 1.0f);
  // Nearest keeps the input's depths only.
  const auto n = planar::resampleSquare(s, 320, planar::DepthResampling::kNearest);
  cv::Mat other = (n.depth != 0.9f) & (n.depth != 1.0f);
  EXPECT_EQ(cv::countNonZero(other), 0);
  // A non-square image is refused.
  planar::JacquardSample wide;
  wide.depth = cv::Mat(10, 20, CV_32FC1);
  EXPECT_THROW(planar::resampleSquare(wide, 5), planar::JacquardError);
}
