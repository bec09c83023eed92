// Per-stage timing of the perception core on ONE core (everything here is single-threaded; PCL's
// RANSAC runs sequentially): a 640×480 frame of the GIGA side view (docs/simulation.md) with the
// table and five objects, rendered once by the simulated camera, then
//   depth → cloud (camera frame), the same pass with the transform to world fused in,
//   and segmentObjects' stages: crop, voxel grid, RANSAC table fit, table removal, clustering,
//   object descriptors, total,
// each repeated and reported as median / min / p90 in milliseconds. Reference: depth_image_proc's
// back-projection ≈ 0.25 ms for 640×480 on one core; the same run times a plain
// nested loop in depth_image_proc's style (x = (u − cx)·d/fx per pixel into a PCL cloud) and
// prints DepthToCloud's ratio to it, counts heap allocations per DepthToCloud::convert
// (allocation_counter.h interposes malloc & co.: expected 0), and times the Euclidean
// clustering of the same frame both ways (grid vs PCL octree), and the depth pre-filter
// (perception/depth_filter.h): median 5 × 5, the flying-pixel test (r = 1, 2), median 5 (gated
// at 2 mm) + r = 1 as config/tools/declutter.yaml runs them. Last, the whole frame with that
// filter in front, DepthFilter + DepthSegmenter against the previous implementation
// (test/perception/reference_perception.h) alternating frame by frame, with and without the
// filter: median / min / p90 / p95, the ratio of the medians and the load average.
//
//   ./bench_perception [frames=200] [noise=none|dex|...]
#include <algorithm>
#include <cmath>
#include <limits>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "../test/perception/allocation_counter.h"
#include "../test/perception/reference_perception.h"
#include "../test/sim/test_meshes.h"
#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/perception/depth_filter.h"
#include "graspldm_ros/perception/depth_segmenter.h"
#include "graspldm_ros/perception/depth_to_cloud.h"
#include "graspldm_ros/perception/object_segmentation.h"
#include "graspldm_ros/sim/depth_noise.h"
#include "graspldm_ros/sim/depth_renderer.h"
#include "graspldm_ros/sim/pinhole_camera.h"

namespace gp = graspldm_ros::perception;
namespace gs = graspldm_ros::sim;

namespace {

using Clock = std::chrono::steady_clock;

using graspldm_ros::sim::testing::pose;

/// Table + five objects resting in VGN's 0.30 m workspace (lower corner at the world origin).
std::vector<gs::SceneMesh> benchScene() {
  namespace t = gs::testing;
  std::vector<gs::SceneMesh> s;
  s.push_back(gs::makePlane(0));
  s.push_back(t::sceneMesh(1, pose(0.07, 0.09, 0.035, 0.0), t::icosphere(0.035, 4)));
  s.push_back(t::sceneMesh(2, pose(0.20, 0.08, 0.03, 0.5), t::box({0.04, 0.025, 0.03}, 16)));
  s.push_back(t::sceneMesh(3, pose(0.15, 0.20, 0.05, 0.0), t::cylinder(0.03, 0.10, 48, 30)));
  s.push_back(t::sceneMesh(4, pose(0.245, 0.22, 0.02, -0.3), t::box({0.03, 0.03, 0.02}, 15)));
  s.push_back(
      t::sceneMesh(5, pose(0.05, 0.225, 0.025, 0.2, 1.5707963), t::cylinder(0.025, 0.09, 64, 22)));
  return s;
}

/// depth_image_proc's convertDepth loop, as simple as it is written there: per pixel, test the
/// depth, then x = (u − cx)·d/fx, y = (v − cy)·d/fy (constant 1/f hoisted), into a PCL cloud.
void plainBackProjection(const cv::Mat& depth, const gs::CameraIntrinsics& k,
                         pcl::PointCloud<pcl::PointXYZ>& cloud) {
  const float bad = std::numeric_limits<float>::quiet_NaN();
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
  const float inv_fx = 1.0f / static_cast<float>(k.fx), inv_fy = 1.0f / static_cast<float>(k.fy);
  auto out = cloud.begin();
  for (int v = 0; v < depth.rows; ++v) {
    const float* row = depth.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u, ++out) {
      const float d = row[u];
      if (!std::isfinite(d) || d <= 0.0f) {
        out->x = out->y = out->z = bad;
        continue;
      }
      out->x = (static_cast<float>(u) - cx) * d * inv_fx;
      out->y = (static_cast<float>(v) - cy) * d * inv_fy;
      out->z = d;
    }
  }
}

struct Stats {
  double median = 0, min = 0, p90 = 0, p95 = 0;
};

Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  Stats s;
  s.min = v.front();
  s.median = v[v.size() / 2];
  s.p90 = v[std::min(v.size() - 1, v.size() * 9 / 10)];
  s.p95 = v[std::min(v.size() - 1, v.size() * 95 / 100)];
  return s;
}

double loadAverage() {
  double load[1] = {0.0};
  return getloadavg(load, 1) == 1 ? load[0] : -1.0;
}

template <typename F>
std::vector<double> timeIt(int repeats, F&& f) {
  std::vector<double> ms;
  ms.reserve(static_cast<std::size_t>(repeats));
  for (int i = 0; i < repeats; ++i) {
    const auto t = Clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
  }
  return ms;
}

void row(const char* name, const Stats& s, const char* note = "") {
  std::printf("| %-46s | %8.3f | %8.3f | %8.3f | %s\n", name, s.median, s.min, s.p90, note);
}

}  // namespace

int main(int argc, char** argv) {
  std::string frames_text = "200", noise_model = "none";
  graspldm_ros::core::cli::Parser cli(
      "bench_perception",
      "Per-stage timing of the perception core on one core (640x480 GIGA side "
      "view, five objects): median / min / p90 in ms.");
  cli.positional("FRAMES", frames_text, "frames timed (at least 5)");
  cli.positional("NOISE", noise_model,
                 "depth noise model of the frame (none dex lateral blur depth stereo)");
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  int frames = 0;
  try {
    frames = std::max(5, graspldm_ros::core::cli::parseInt("FRAMES", frames_text));
  } catch (const graspldm_ros::core::cli::BadValue& e) {
    return cli.fail(e.what());
  }
  cv::setNumThreads(1);

  const gs::CameraIntrinsics k;
  const Eigen::Isometry3d camera_from_world = gs::SphereViewpoint::gigaSideView().cameraFromWorld();
  const Eigen::Isometry3f world_from_camera = camera_from_world.inverse().cast<float>();
  gs::DepthRenderer renderer(k);
  cv::Mat depth;
  renderer.render(benchScene(), camera_from_world, depth);
  gs::DepthNoise noise(noise_model, 1);
  noise.apply(depth);
  cv::Mat depth_mm(depth.size(), CV_16UC1);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const float d = depth.at<float>(v, u);
      depth_mm.at<std::uint16_t>(v, u) =
          std::isfinite(d) && d > 0 ? static_cast<std::uint16_t>(d * 1000.0f + 0.5f) : 0;
    }

  const gp::DepthToCloud converter(k);
  Eigen::Matrix3Xf points;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  const int cloud_repeats = std::max(frames * 10, 200);
  converter.convert(depth, points);  // warm-up: allocate outputs
  converter.convert(depth, cloud, &world_from_camera);

  const Stats eigen_cam = stats(timeIt(cloud_repeats, [&] { converter.convert(depth, points); }));
  const Stats eigen_world =
      stats(timeIt(cloud_repeats, [&] { converter.convert(depth, points, &world_from_camera); }));
  const Stats pcl_cam = stats(timeIt(cloud_repeats, [&] { converter.convert(depth, cloud); }));
  const Stats pcl_world =
      stats(timeIt(cloud_repeats, [&] { converter.convert(depth, cloud, &world_from_camera); }));
  const Stats mm_world =
      stats(timeIt(cloud_repeats, [&] { converter.convert(depth_mm, cloud, &world_from_camera); }));
  pcl::PointCloud<pcl::PointXYZ> plain_cloud(static_cast<std::uint32_t>(k.width),
                                             static_cast<std::uint32_t>(k.height));
  const Stats plain =
      stats(timeIt(cloud_repeats, [&] { plainBackProjection(depth, k, plain_cloud); }));

  // Heap allocations inside convert() once the outputs are sized (every overload and encoding).
  const long allocations_before = graspldm_ros::testing::heapAllocations();
  constexpr int kAllocationFrames = 20;
  for (int i = 0; i < kAllocationFrames; ++i) {
    converter.convert(depth, cloud, &world_from_camera);
    converter.convert(depth_mm, cloud);
    converter.convert(depth, points, &world_from_camera);
  }
  const long allocations = graspldm_ros::testing::heapAllocations() - allocations_before;

  Eigen::Matrix3Xf camera_points;
  converter.convert(depth, camera_points);
  Eigen::Matrix3Xf world_points(3, camera_points.cols());
  const Stats separate_transform = stats(timeIt(cloud_repeats, [&] {
    world_points.noalias() = world_from_camera.linear() * camera_points;
    world_points.colwise() += world_from_camera.translation();
  }));

  converter.convert(depth, cloud, &world_from_camera);
  // The same pipeline with PCL's Euclidean clustering (octree), for comparison.
  gp::SegmentationParams params;
  params.cluster_search = gp::ClusterSearch::kOctree;
  std::vector<double> pcl_cluster_ms, pcl_pipeline_ms;
  for (int i = 0; i < std::max(5, frames / 4); ++i) {
    const auto t = Clock::now();
    converter.convert(depth, cloud, &world_from_camera);
    pcl_cluster_ms.push_back(gp::segmentObjects(cloud, params).timings.cluster_ms);
    pcl_pipeline_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
  }
  params.cluster_search = gp::ClusterSearch::kGrid;
  std::vector<double> crop, voxel, ransac, removal, cluster, objects, total, pipeline;
  std::size_t n_objects = 0, n_scene = 0, n_cropped = 0, n_above = 0;
  std::string message;
  for (int i = 0; i < frames; ++i) {
    const auto t = Clock::now();
    converter.convert(depth, cloud, &world_from_camera);
    const gp::SegmentationResult r = gp::segmentObjects(cloud, params);
    pipeline.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    crop.push_back(r.timings.crop_ms);
    voxel.push_back(r.timings.voxel_ms);
    ransac.push_back(r.timings.table_ms);
    removal.push_back(r.timings.table_removal_ms);
    cluster.push_back(r.timings.cluster_ms);
    objects.push_back(r.timings.objects_ms);
    total.push_back(r.timings.total_ms);
    n_objects = r.objects.size();
    n_scene = static_cast<std::size_t>(r.scene.cols());
    n_cropped = r.cropped_points;
    n_above = r.above_table_points;
    message = r.message;
  }

  // Depth pre-filter stages, and the pipeline with config/tools/declutter.yaml's filter in front.
  auto filterStats = [&](const gp::DepthFilterParams& p) {
    gp::DepthFilter filter(p);
    cv::Mat out;
    filter.apply(depth, out);  // warm-up: scratch images
    return stats(timeIt(std::max(frames, 50), [&] { filter.apply(depth, out); }));
  };
  gp::DepthFilterParams median_only, jump_r1, jump_r2, declutter_filter;
  median_only.median_kernel = 5;
  jump_r1.jump_edge_threshold = 0.02f;
  jump_r2.jump_edge_threshold = 0.02f;
  jump_r2.jump_edge_radius = 2;
  // config/tools/declutter.yaml's filter: median 5 gated at 2 mm of estimated noise, r = 1.
  declutter_filter.median_kernel = 5;
  declutter_filter.median_min_noise = 0.002f;
  declutter_filter.jump_edge_threshold = 0.02f;
  declutter_filter.jump_edge_radius = 1;
  gp::DepthFilterParams off_filter;
  const Stats filter_off = filterStats(off_filter);
  const Stats filter_median = filterStats(median_only);
  const Stats filter_jump1 = filterStats(jump_r1);
  const Stats filter_jump2 = filterStats(jump_r2);
  const Stats filter_declutter = filterStats(declutter_filter);
  // The whole frame, previous implementation (reference_perception.h: whole-image filter passes,
  // organised cloud, crop loop, pcl::VoxelGrid, binary-search clustering) against the current
  // one (DepthFilter + DepthSegmenter), alternating frame by frame so both see the same load.
  gp::reference::DepthFilter reference_filter(declutter_filter);
  gp::DepthFilter current_filter(declutter_filter);
  gp::DepthSegmenter segmenter(k);
  cv::Mat filtered, reference_filtered;
  std::vector<double> previous_ms, current_ms, previous_nofilter_ms, current_nofilter_ms;
  std::vector<double> c_filter, c_crop, c_voxel, c_ransac, c_removal, c_cluster, c_objects;
  std::size_t filtered_objects = 0, filtered_valid = 0, reference_objects = 0;
  const double load_before = loadAverage();
  for (int i = 0; i < frames; ++i) {
    auto t = Clock::now();
    reference_filter.apply(depth, reference_filtered);
    converter.convert(reference_filtered, cloud, &world_from_camera);
    reference_objects = gp::reference::segmentObjects(cloud, params).objects.size();
    previous_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    t = Clock::now();
    filtered_valid = current_filter.apply(depth, filtered);
    const gp::SegmentationResult r = segmenter.segment(filtered, world_from_camera, params);
    current_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    filtered_objects = r.objects.size();
    c_filter.push_back(current_filter.stats().total_ms);
    c_crop.push_back(r.timings.crop_ms);
    c_voxel.push_back(r.timings.voxel_ms);
    c_ransac.push_back(r.timings.table_ms);
    c_removal.push_back(r.timings.table_removal_ms);
    c_cluster.push_back(r.timings.cluster_ms);
    c_objects.push_back(r.timings.objects_ms);
    t = Clock::now();
    converter.convert(depth, cloud, &world_from_camera);
    gp::reference::segmentObjects(cloud, params);
    previous_nofilter_ms.push_back(
        std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    t = Clock::now();
    segmenter.segment(depth, world_from_camera, params);
    current_nofilter_ms.push_back(
        std::chrono::duration<double, std::milli>(Clock::now() - t).count());
  }
  const double load_after = loadAverage();
  gp::reference::DepthFilter reference_only(declutter_filter);
  const Stats reference_filter_stats = [&] {
    cv::Mat out;
    reference_only.apply(depth, out);
    return stats(timeIt(std::max(frames, 50), [&] { reference_only.apply(depth, out); }));
  }();

  std::printf(
      "perception, 640x480 GIGA side view, table + 5 objects, noise '%s', %d frames (%d for "
      "depth->cloud), one core\n",
      noise_model.c_str(), frames, cloud_repeats);
  std::printf(
      "result: %zu objects; %zu points cropped -> %zu voxels (3 mm) -> %zu above the table%s%s\n",
      n_objects, n_cropped, n_scene, n_above,
      message.empty() ? "" : "; message: ", message.c_str());
  std::printf("| %-46s | %8s | %8s | %8s |\n", "stage", "median", "min", "p90");
  std::printf("|%s|----------|----------|----------|\n", std::string(48, '-').c_str());
  row("plain loop (depth_image_proc style, PCL XYZ)", plain, "baseline");
  row("depth->cloud, camera frame (Eigen 3xN)", eigen_cam, "ref. depth_image_proc ~0.25");
  row("depth->cloud, camera frame (PCL XYZ)", pcl_cam);
  row("depth->cloud + transform, fused (Eigen)", eigen_world);
  row("depth->cloud + transform, fused (PCL)", pcl_world, "used below");
  row("depth->cloud + transform, fused (PCL, 16UC1)", mm_world);
  row("transform as a separate pass (Eigen 3xN)", separate_transform, "for comparison");
  row("crop (finite check + box, one loop)", stats(crop));
  row("voxel grid (3 mm)", stats(voxel));
  row("RANSAC table plane", stats(ransac));
  row("table band removal + ExtractIndices", stats(removal));
  row("clustering (grid + union-find, used)", stats(cluster));
  row("clustering (PCL octree Euclidean, same frame)", stats(pcl_cluster_ms), "for comparison");
  row("object descriptors (centroid, AABB, PCA box)", stats(objects));
  row("segmentObjects total", stats(total));
  row("pipeline total (depth->world cloud + segment)", stats(pipeline));
  row("pipeline total with PCL clustering", stats(pcl_pipeline_ms), "for comparison");
  row("depth filter off (copy to metres)", filter_off, "median_kernel 0, jump off");
  row("depth filter: median 5x5", filter_median);
  row("depth filter: jump-edge test r = 1", filter_jump1);
  row("depth filter: jump-edge test r = 2", filter_jump2);
  row("depth filter: median 5 (gated) + jump r = 1", filter_declutter,
      "config/tools/declutter.yaml");
  row("previous filter: median 5 (gated) + jump r = 1", reference_filter_stats, "baseline");
  std::printf(
      "\nwhole frame, config/tools/declutter.yaml's filter + depth -> objects "
      "(load average %.2f before, %.2f after):\n",
      load_before, load_after);
  std::printf("| %-46s | %8s | %8s | %8s | %8s |\n", "frame", "median", "min", "p90", "p95");
  std::printf("|%s|----------|----------|----------|----------|\n", std::string(48, '-').c_str());
  auto frameRow = [](const char* name, const Stats& s) {
    std::printf("| %-46s | %8.3f | %8.3f | %8.3f | %8.3f |\n", name, s.median, s.min, s.p90, s.p95);
  };
  const Stats previous = stats(previous_ms), current = stats(current_ms);
  const Stats previous_nofilter = stats(previous_nofilter_ms),
              current_nofilter = stats(current_nofilter_ms);
  frameRow("previous: filter + cloud + segmentObjects", previous);
  frameRow("current: filter + DepthSegmenter", current);
  frameRow("  current: depth filter", stats(c_filter));
  frameRow("  current: back-projection fused with the crop", stats(c_crop));
  frameRow("  current: voxel grid (radix sort)", stats(c_voxel));
  frameRow("  current: RANSAC table plane (PCL)", stats(c_ransac));
  frameRow("  current: table band removal", stats(c_removal));
  frameRow("  current: clustering (grid, cursors)", stats(c_cluster));
  frameRow("  current: object descriptors", stats(c_objects));
  frameRow("previous, no filter: cloud + segmentObjects", previous_nofilter);
  frameRow("current, no filter: DepthSegmenter", current_nofilter);
  std::printf(
      "current / previous, median: %.2f with the filter (%.3f / %.3f ms), %.2f without (%.3f / "
      "%.3f ms); objects %zu / %zu\n",
      current.median / previous.median, current.median, previous.median,
      current_nofilter.median / previous_nofilter.median, current_nofilter.median,
      previous_nofilter.median, filtered_objects, reference_objects);
  std::printf(
      "DepthToCloud (camera frame, PCL) / plain loop: %.2f (median %.3f / %.3f ms); with the "
      "transform fused: %.2f\n",
      pcl_cam.median / plain.median, pcl_cam.median, plain.median, pcl_world.median / plain.median);
  std::printf("with the declutter filter: %zu of %d pixels valid, %zu objects\n", filtered_valid,
              depth.rows * depth.cols, filtered_objects);
  std::printf("heap allocations in DepthToCloud::convert: %ld in %d calls (%s)\n", allocations,
              3 * kAllocationFrames, allocations == 0 ? "none per frame" : "ALLOCATES PER FRAME");
  return allocations == 0 ? 0 : 1;
}
