// plot_grasp_maps: the ground-truth grasp maps of one scene of a planar dataset or of the
// Jacquard layout as a PNG figure (docs/planar.md "Ground-truth maps"): the depth with its
// rectangles, then the binary, soft and strong quality maps per angle bin.
//   plot_grasp_maps --dataset DIR --scene OBJECT:K --bins 3 --out maps.png
//   plot_grasp_maps --depth X_perfect_depth.tiff --grasps X_grasps.txt --out maps.png
//   plot_grasp_maps --jacquard-root DIR --scene K --bins 3 --out maps.png
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/planar/grasp_map_figure.h"
#include "graspldm_ros/planar/jacquard_io.h"
#include "graspldm_ros/planar/planar_dataset.h"

namespace cli = graspldm_ros::core::cli;
namespace planar = graspldm_ros::planar;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  std::string depth_path, grasps_path, root, dataset, scene_arg, out, resampling = "area";
  int size = 320;
  planar::GraspMapFigureOptions options;
  cli::Parser cli("plot_grasp_maps",
                  "Draws the ground-truth grasp maps (binary, soft and strong Gaussian quality, "
                  "per angle bin) of one scene of a planar dataset or of the Jacquard layout as a "
                  "PNG figure.");
  cli.footer(
      "examples:\n"
      "  plot_grasp_maps --dataset planar_data --scene box_00003:2 --bins 3 --out maps.png\n"
      "  plot_grasp_maps --depth 0_x_perfect_depth.tiff --grasps 0_x_grasps.txt --out maps.png\n"
      "  plot_grasp_maps --jacquard-root Jacquard_Dataset_0 --scene 3 --bins 3 --out maps.png");
  cli.add("--depth", depth_path, "depth image, 32-bit float TIFF (with --grasps)", "FILE");
  cli.add("--grasps", grasps_path, "grasps file, lines x;y;theta;w;h (with --depth)", "FILE");
  cli.add("--dataset", dataset,
          "a planar dataset folder (generate_planar_dataset; with --scene OBJECT[:K])", "DIR");
  cli.add("--jacquard-root", root, "a Jacquard-layout folder, searched recursively (with --scene)",
          "DIR");
  cli.add("--scene", scene_arg,
          "scene of --dataset: OBJECT[:K] (K = 0 when left out); of --jacquard-root: its index "
          "in the sorted scan, or its prefix (k_objectid)",
          "K");
  cli.add("--bins", options.bins, "angle bins N (rows of the figure)", 1, 180);
  cli.add("--sigma-soft", options.sigma_soft, "sigma of the soft map", 1e-6);
  cli.add("--sigma-strong", options.sigma_strong, "sigma of the strong map", 1e-6);
  cli.add("--size", size, "resample the square scene to SIZE x SIZE first (0 keeps its size)", 0,
          8192)
      .valueName("SIZE");
  cli.add("--resample", resampling, "depth resampling: area (mean depth) or nearest",
          "area|nearest");
  cli.out(out, "PNG file written").valueName("PNG").required();
  if (const auto exit = cli.parse(argc, argv)) return *exit;

  const bool by_files = !depth_path.empty() || !grasps_path.empty();
  const bool by_dataset = !dataset.empty();
  const bool by_root = !root.empty() || (!scene_arg.empty() && !by_dataset);
  if (int(by_files) + int(by_root) + int(by_dataset) != 1)
    return cli.fail(
        "give one of --dataset and --scene, --depth and --grasps, or --jacquard-root and --scene");
  if (by_dataset && scene_arg.empty()) return cli.fail("--dataset needs --scene OBJECT[:K]");
  if (by_files && (depth_path.empty() || grasps_path.empty()))
    return cli.fail("--depth and --grasps go together");
  if (by_root && (root.empty() || scene_arg.empty()))
    return cli.fail("--jacquard-root and --scene go together");
  if (resampling != "area" && resampling != "nearest")
    return cli.fail("--resample: expected area or nearest, got '" + resampling + "'");

  try {
    planar::JacquardSample sample;
    std::string name;
    if (by_dataset) {
      const planar::PlanarDatasetReader reader(dataset);
      const auto colon = scene_arg.rfind(':');
      const std::string object = scene_arg.substr(0, colon);
      int k = 0;
      if (colon != std::string::npos) {
        const std::string index = scene_arg.substr(colon + 1);
        if (index.empty() || index.find_first_not_of("0123456789") != std::string::npos ||
            index.size() > 6)
          return cli.fail("--scene " + scene_arg + ": expected OBJECT or OBJECT:K");
        k = std::stoi(index);
      }
      const planar::PlanarScene scene = reader.loadScene(object, k);
      sample.depth = scene.depth;
      sample.grasps = scene.successes;
      name = object + ":" + std::to_string(k);
    } else if (by_files) {
      sample.depth = planar::readJacquardDepth(depth_path);
      sample.grasps = planar::readJacquardGrasps(grasps_path);
      name = fs::path(depth_path).filename().string();
    } else {
      const auto scenes = planar::scanJacquard(root);
      if (scenes.empty()) throw std::runtime_error(root + ": no Jacquard scene under it");
      const planar::JacquardScene* scene = nullptr;
      if (scene_arg.find_first_not_of("0123456789") == std::string::npos) {
        const unsigned long k = std::stoul(scene_arg);
        if (k >= scenes.size())
          return cli.fail("--scene " + scene_arg + ": " + root + " has " +
                          std::to_string(scenes.size()) + " scenes (0 to " +
                          std::to_string(scenes.size() - 1) + ")");
        scene = &scenes[k];
      } else {
        for (const auto& s : scenes) {
          if (s.prefix == scene_arg) scene = &s;
        }
        if (!scene) return cli.fail("--scene " + scene_arg + ": no such prefix under " + root);
      }
      sample = planar::readJacquardScene(*scene);
      name = scene->object_id + "/" + scene->prefix;
    }
    const int original = sample.depth.cols;
    if (size > 0 && (sample.depth.rows != size || sample.depth.cols != size)) {
      sample = planar::resampleSquare(sample, size,
                                      resampling == "area" ? planar::DepthResampling::kArea
                                                           : planar::DepthResampling::kNearest);
    }
    options.title = name + " (" + std::to_string(original) + " px -> " +
                    std::to_string(sample.depth.cols) + " px)";
    const cv::Mat figure = planar::graspMapFigure(sample.depth, sample.grasps, options);
    if (!cv::imwrite(out, figure)) throw std::runtime_error(out + ": cannot write the PNG");
    std::cout << "plot_grasp_maps: " << name << ", " << sample.grasps.size() << " rectangles, "
              << sample.depth.cols << " x " << sample.depth.rows << " px, " << options.bins
              << " bin(s) -> " << out << " (" << figure.cols << " x " << figure.rows << ")\n";
  } catch (const std::exception& e) {
    std::cerr << "plot_grasp_maps: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
