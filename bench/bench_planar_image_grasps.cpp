// What one ~detect_grasps request of planar_grasp_node costs in the core, on ONE core: a 640×480
// top-down frame (table, a box and a cylinder, 0.5 m above, VGN's intrinsics) rendered once,
// then per stage, median / min / p90 in ms over the repeats:
//   the window's resize to 320² over the valid depths only (resizeValidDepth, hole-free and with
//   2 % holes) against the plain cv::resize INTER_AREA the dataset uses (the same-run baseline,
//   ratios printed), the geometric
//   predictor on the 320² input, toTopDown of its rectangles, the Q image, and the whole
//   ImageGraspDetector::detect (window 384 px and the whole 480 px square).
//
//   ./bench_planar_image_grasps [--repeats N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/core/mesh_primitives.h"
#include "graspldm_ros/planar/planar_dataset.h"
#include "graspldm_ros/planar/planar_image_grasps.h"
#include "graspldm_ros/sim/depth_renderer.h"

namespace planar = graspldm_ros::planar;
namespace sim = graspldm_ros::sim;
namespace core = graspldm_ros::core;

namespace {

using Clock = std::chrono::steady_clock;

struct Stats {
  double median = 0, min = 0, p90 = 0;
};

Stats time(const std::function<void()>& run, int repeats) {
  run();  // warm-up: allocations, caches
  std::vector<double> ms;
  ms.reserve(static_cast<std::size_t>(repeats));
  for (int i = 0; i < repeats; ++i) {
    const auto start = Clock::now();
    run();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  std::sort(ms.begin(), ms.end());
  return {ms[ms.size() / 2], ms.front(), ms[std::min(ms.size() - 1, ms.size() * 9 / 10)]};
}

void row(const char* name, const Stats& s) {
  std::printf("| %-44s | %8.3f | %8.3f | %8.3f |\n", name, s.median, s.min, s.p90);
}

planar::CameraImage frame() {
  std::vector<sim::SceneMesh> scene{sim::makePlane(0)};
  const core::Mesh box = core::makeBox(Eigen::Vector3d(0.03, 0.015, 0.02), 8);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() << 0.10, 0.15, 0.02;
  scene.push_back({1, pose, box.vertices(), box.triangles()});
  const core::Mesh cyl = core::makeCylinder(0.02, 0.07, 64, 8);
  pose = Eigen::Isometry3d::Identity();
  pose.translation() << 0.21, 0.16, 0.035;
  scene.push_back({2, pose, cyl.vertices(), cyl.triangles()});
  planar::CameraImage image;
  const Eigen::Isometry3d camera_from_world =
      planar::topDownCameraFromWorld(Eigen::Vector3d(0.15, 0.15, 0.0), 0.5);
  sim::DepthRenderer renderer(image.intrinsics);
  image.depth = renderer.renderDepth(scene, camera_from_world);
  image.target_from_camera = camera_from_world.inverse();
  return image;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 200;
  graspldm_ros::core::cli::Parser cli(
      "bench_planar_image_grasps",
      "Per-stage cost of planar_grasp_node's core on one core (640x480 top-down frame, a box "
      "and a cylinder): median / min / p90 in ms.");
  cli.add("--repeats", repeats, "timed repetitions per stage", 5, 1000000);
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  cv::setNumThreads(1);
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) < 0) load[0] = load[1] = load[2] = -1;

  const planar::CameraImage image = frame();
  const planar::ImageGraspDetector detector(planar::makeImagePredictor("geometric"),
                                            planar::GripperRange{}, planar::ImageGraspOptions{});
  const planar::ImageGraspResult result = detector.detect(image);
  const cv::Mat crop = image.depth(
      cv::Rect(result.window.x0, result.window.y0, result.window.size, result.window.size));
  planar::PlanarScene scene;
  scene.depth = result.input_depth;
  scene.view = result.input_view;
  const std::vector<planar::PlanarGrasp> ranked = detector.predictor().predict(scene);

  cv::Mat out;
  const Stats area =
      time([&] { cv::resize(crop, out, cv::Size(320, 320), 0, 0, cv::INTER_AREA); }, repeats);
  const Stats valid = time([&] { out = planar::resizeValidDepth(crop, 320); }, repeats);
  // A real camera's holes: every 50th pixel without a reading (the weighted path).
  cv::Mat holes = crop.clone();
  for (int i = 0; i < holes.rows * holes.cols; i += 50)
    holes.at<float>(i / holes.cols, i % holes.cols) = 0.0f;
  const Stats valid_holes = time([&] { out = planar::resizeValidDepth(holes, 320); }, repeats);
  const Stats predict = time([&] { (void)detector.predictor().predict(scene); }, repeats);
  const Stats top_down = time(
      [&] {
        for (const auto& g : ranked)
          (void)planar::toTopDown(g, result.input_depth, result.input_view, 0.1034);
      },
      repeats);
  const Stats quality = time([&] { out = planar::renderQuality(320, 320, ranked); }, repeats);
  const Stats whole = time([&] { (void)detector.detect(image); }, repeats);
  planar::ImageGraspOptions fit = detector.options();
  fit.window.size = 0;
  const Stats whole_fit = time([&] { (void)detector.detect(image, fit); }, repeats);

  std::printf("bench_planar_image_grasps: %d repeats, 1 thread, load average %.2f %.2f %.2f\n",
              repeats, load[0], load[1], load[2]);
  std::printf("%s\n", result.summary().c_str());
  std::printf("| %-44s | %8s | %8s | %8s |\n", "stage", "median", "min", "p90");
  std::printf("|---|---:|---:|---:|\n");
  row("resize 384^2 -> 320^2, cv::resize INTER_AREA", area);
  row("resize 384^2 -> 320^2, resizeValidDepth", valid);
  row("  the same with 2 % holes", valid_holes);
  row("geometric predictor, 320^2", predict);
  char label[64];
  std::snprintf(label, sizeof label, "toTopDown x %zu rectangles", ranked.size());
  row(label, top_down);
  row("Q image (renderQuality)", quality);
  row("detect, window 384 px (the default)", whole);
  row("detect, window 480 px (window_size 0)", whole_fit);
  std::printf("resizeValidDepth / INTER_AREA (medians): %.2f hole-free, %.2f with holes\n",
              valid.median / area.median, valid_holes.median / area.median);
  return 0;
}
