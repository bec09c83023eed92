// bench_planar: one depth image → ranked grasps per planar network, one thread: the forward pass
// and the whole prediction (normalisation, forward, smoothing, peaks), median and p95, with each
// network's parameters and MACs; the geometric predictor on the same image as the non-learned
// baseline. Untrained weights from each shipped config unless --model folders are given.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/planar/planar_dataset.h"
#include "graspldm_ros/planar/planar_network.h"
#include "graspldm_ros/planar/planar_predictor.h"

namespace {

namespace cli = graspldm_ros::core::cli;
namespace planar = graspldm_ros::planar;

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  in >> a >> b >> c;
  std::ostringstream s;
  s << a << " " << b << " " << c;
  return s.str();
}

struct Stats {
  double median_ms = 0, p95_ms = 0;
};

template <typename F>
Stats time(int repeats, F&& f) {
  f();  // warm-up (first allocations, lazy init)
  std::vector<double> ms;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  Stats s;
  s.median_ms = ms[ms.size() / 2];
  s.p95_ms = ms[std::min(ms.size() - 1, static_cast<std::size_t>(0.95 * ms.size()))];
  return s;
}

/// A box and a cylinder on a table seen from 0.5 m (when no --data is given).
cv::Mat syntheticDepth(int side) {
  cv::Mat d(side, side, CV_32F, cv::Scalar(0.5f));
  cv::rectangle(d, cv::Rect(side / 3, side / 3, side / 5, side / 8), cv::Scalar(0.45f), cv::FILLED);
  cv::circle(d, {2 * side / 3, 2 * side / 3}, side / 12, cv::Scalar(0.43f), cv::FILLED);
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> models;
  std::string data_dir, scene_name;
  int repeats = 20, size = 320;
  cli::Parser cli(
      "bench_planar",
      "Latency of the planar networks on one depth image, one thread: forward pass "
      "and whole prediction (median, p95), parameters and MACs, next to the geometric "
      "predictor. Untrained weights of config/tools/planar_{ggcnn2,grconvnet,unet}.yaml "
      "at their input_size and at full size unless --model is given.");
  cli.add("--model", models, "model folders written by train_planar (replaces the defaults)",
          "DIR");
  cli.add("--data", data_dir, "take the image from this planar dataset (default: a synthetic one)",
          "DIR");
  cli.add("--scene", scene_name, "the dataset's scene OBJECT[:K] (default: the first)",
          "OBJECT[:K]");
  cli.add("--repeats", repeats, "timed repetitions per row", 3);
  cli.add("--size", size, "side of the synthetic image", 32);
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  try {
    cv::Mat depth = syntheticDepth(size);
    if (!data_dir.empty()) {
      const planar::PlanarDatasetReader reader(data_dir);
      std::string object = reader.objects().front().name;
      int k = 0;
      if (!scene_name.empty()) {
        const auto colon = scene_name.find(':');
        object = scene_name.substr(0, colon);
        if (colon != std::string::npos) k = std::stoi(scene_name.substr(colon + 1));
      }
      depth = reader.loadScene(object, k).depth;
    }
    struct Row {
      std::string name;
      std::unique_ptr<planar::NetworkPredictor> predictor;
    };
    std::vector<Row> rows;
    if (models.empty()) {
      for (const std::string net : {"ggcnn2", "grconvnet", "unet"}) {
        const auto path = graspldm_ros::paths::packagePath("config/tools/planar_" + net + ".yaml");
        planar::PlanarModelConfig c = planar::PlanarModelConfig::fromYaml(path);
        for (int side : {c.network.input_size, 0}) {
          planar::PlanarModelConfig ci = c;
          ci.network.input_size = side;
          rows.push_back(
              {net + " @" + std::to_string(side > 0 ? side : depth.cols) + " (untrained)",
               std::make_unique<planar::NetworkPredictor>(ci, 1, 1)});
        }
      }
    } else {
      for (const auto& m : models) rows.push_back({m, planar::NetworkPredictor::load(m, 1)});
    }
    std::cout << "bench_planar: " << depth.cols << " x " << depth.rows << " depth image, 1 thread, "
              << repeats << " repeats; load average " << loadAverage() << "\n\n";
    std::cout << "| predictor | parameters | input | GMACs | forward (ms) | pre + post (ms) | "
                 "predict median / p95 (ms) | GMAC/s |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
    std::cout << std::fixed;
    for (auto& r : rows) {
      const auto& c = r.predictor->config();
      const int side = planar::networkInputSize(c.network, depth.cols);
      const double gmacs = planar::forwardMacs(c.network, side) * 1e-9;
      const Stats predict = time(repeats, [&] { r.predictor->predictDepth(depth); });
      // Pre- and post-processing alone (normalisation, Q smoothing, peaks) on this image's maps
      // at the network's resolution; the forward pass is the rest.
      planar::GraspMaps full(1, 1, 1);
      r.predictor->predictDepth(depth, &full);
      planar::GraspMaps small(side, side, c.network.bins);
      for (int q = 0; q < 4; ++q)
        for (int b = 0; b < c.network.bins; ++b) {
          cv::Mat dst = small.channel(static_cast<planar::GraspMaps::Quantity>(q), b);
          cv::resize(full.channel(static_cast<planar::GraspMaps::Quantity>(q), b), dst, dst.size());
        }
      const Stats post = time(repeats, [&] {
        planar::normaliseDepth(depth, side);
        planar::GraspMaps m = small;
        for (int b = 0; b < m.bins() && c.prediction.smooth_sigma > 0; ++b) {
          cv::Mat q = m.channel(planar::GraspMaps::kQuality, b);
          cv::GaussianBlur(q, q, cv::Size(0, 0), c.prediction.smooth_sigma);
        }
        planar::mapsToGrasps(m, c.maps.max_width_px, c.prediction);
      });
      const double forward_ms = std::max(1e-3, predict.median_ms - post.median_ms);
      std::cout << "| " << r.name << " | " << planar::parameterCount(c.network) << " | " << side
                << " | " << std::setprecision(2) << gmacs << " | " << std::setprecision(1)
                << forward_ms << " | " << post.median_ms << " | " << predict.median_ms << " / "
                << predict.p95_ms << " | " << gmacs / (forward_ms * 1e-3) << " |\n";
    }
    planar::PlanarScene scene;
    scene.depth = depth;
    planar::GeometricPredictor geometric;
    const Stats g = time(repeats, [&] { geometric.predict(scene); });
    std::cout << "| geometric (baseline) | - | " << depth.cols << " | - | - | - | "
              << std::setprecision(1) << g.median_ms << " / " << g.p95_ms << " | - |\n";
    std::cout << "\nload average at the end " << loadAverage() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "bench_planar: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
