// Per-stage timing of the simulated depth camera on ONE core: a 640×480 frame of the GIGA side
// view with the table and five objects of ~3–5k triangles each, rendered with and without the
// instance mask, and each noise model applied to that frame. The "fps" column is frames per
// second of the stage alone. OpenCV is pinned to one thread (cv::setNumThreads(1)).
//
//   ./bench_depth_renderer [--benchmark_min_time=0.5]
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "../test/sim/test_meshes.h"
#include "graspldm_ros/sim/depth_noise.h"
#include "graspldm_ros/sim/depth_renderer.h"
#include "graspldm_ros/sim/pinhole_camera.h"

namespace gs = graspldm_ros::sim;

namespace {

using graspldm_ros::sim::testing::pose;

/// Table + five objects resting in VGN's 0.30 m workspace (lower corner at the world origin).
const std::vector<gs::SceneMesh>& benchScene() {
  static const std::vector<gs::SceneMesh> scene = [] {
    namespace t = gs::testing;
    std::vector<gs::SceneMesh> s;
    s.push_back(gs::makePlane(0));                                                     // table
    s.push_back(t::sceneMesh(1, pose(0.08, 0.08, 0.04, 0.3), t::icosphere(0.04, 4)));  // 5120
    s.push_back(
        t::sceneMesh(2, pose(0.20, 0.10, 0.03, 0.7), t::box({0.05, 0.03, 0.03}, 16)));  // 3072
    s.push_back(
        t::sceneMesh(3, pose(0.12, 0.20, 0.06, 0.0), t::cylinder(0.03, 0.12, 48, 30)));  // 2976
    s.push_back(t::sceneMesh(4, pose(0.23, 0.22, 0.025, 1.2, 1.5708),
                             t::cylinder(0.025, 0.10, 64, 22)));  // 2944
    s.push_back(
        t::sceneMesh(5, pose(0.05, 0.22, 0.02, -0.4), t::box({0.04, 0.04, 0.02}, 15)));  // 2700
    return s;
  }();
  return scene;
}

const Eigen::Isometry3d& benchCamera() {
  static const Eigen::Isometry3d camera = gs::SphereViewpoint::gigaSideView().cameraFromWorld();
  return camera;
}

void setFps(benchmark::State& state) {
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_RenderDepth(benchmark::State& state) {
  gs::DepthRenderer renderer{gs::CameraIntrinsics{}};
  cv::Mat depth;
  for (auto _ : state) {
    renderer.render(benchScene(), benchCamera(), depth);
    benchmark::DoNotOptimize(depth.data);
  }
  setFps(state);
}
BENCHMARK(BM_RenderDepth)->Unit(benchmark::kMillisecond);

void BM_RenderDepthAndMask(benchmark::State& state) {
  gs::DepthRenderer renderer{gs::CameraIntrinsics{}};
  cv::Mat depth, mask;
  for (auto _ : state) {
    renderer.render(benchScene(), benchCamera(), depth, &mask);
    benchmark::DoNotOptimize(mask.data);
  }
  setFps(state);
}
BENCHMARK(BM_RenderDepthAndMask)->Unit(benchmark::kMillisecond);

void BM_RenderTableOnly(benchmark::State& state) {
  gs::DepthRenderer renderer{gs::CameraIntrinsics{}};
  const std::vector<gs::SceneMesh> table = {benchScene().front()};
  cv::Mat depth;
  for (auto _ : state) {
    renderer.render(table, benchCamera(), depth);
    benchmark::DoNotOptimize(depth.data);
  }
  setFps(state);
}
BENCHMARK(BM_RenderTableOnly)->Unit(benchmark::kMillisecond);

// Each noise model applied in place to a copy of the rendered frame; "copy" is that copy alone.
void BM_Noise(benchmark::State& state, const std::string& model) {
  gs::DepthRenderer renderer{gs::CameraIntrinsics{}};
  const cv::Mat clean = renderer.renderDepth(benchScene(), benchCamera());
  gs::DepthNoise noise(model, 1);
  cv::Mat frame;
  for (auto _ : state) {
    clean.copyTo(frame);
    noise.apply(frame);
    benchmark::DoNotOptimize(frame.data);
  }
  setFps(state);
}
BENCHMARK_CAPTURE(BM_Noise, copy_only, std::string("none"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Noise, dex, std::string("dex"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Noise, lateral, std::string("lateral"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Noise, blur, std::string("blur"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Noise, depth, std::string("depth"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Noise, stereo, std::string("stereo"))->Unit(benchmark::kMillisecond);

// What a simulated camera publishes per frame with VGN's noise: render depth + mask, then dex.
void BM_FrameDepthMaskDex(benchmark::State& state) {
  gs::DepthRenderer renderer{gs::CameraIntrinsics{}};
  gs::DepthNoise noise("dex", 1);
  cv::Mat depth, mask;
  for (auto _ : state) {
    renderer.render(benchScene(), benchCamera(), depth, &mask);
    noise.apply(depth);
    benchmark::DoNotOptimize(depth.data);
  }
  setFps(state);
}
BENCHMARK(BM_FrameDepthMaskDex)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  std::size_t triangles = 0;
  for (const auto& m : benchScene()) triangles += static_cast<std::size_t>(m.triangles.cols());
  gs::DepthRenderer renderer{gs::CameraIntrinsics{}};
  cv::Mat depth, mask;
  renderer.render(benchScene(), benchCamera(), depth, &mask);
  int valid = 0, objects = 0;
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      valid += std::isnan(depth.at<float>(v, u)) ? 0 : 1;
      objects += mask.at<std::int32_t>(v, u) != 0 ? 1 : 0;
    }
  std::printf("scene: table + %zu objects, %zu triangles; 640x480, GIGA side view; one thread\n",
              benchScene().size() - 1, triangles);
  std::printf("frame: %d valid depth pixels, %d object pixels\n", valid, objects);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
