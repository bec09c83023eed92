// sample_grasps --model MODEL_DIR --data DATASET_DIR --object NAME [--view K] [--num N]
//               [--sampler ddim|ddpm|vae] [--steps K] [--seed S] [--jobs N]  (--help lists them)
//
// Runs GraspLdm::generate on one partial view of a dataset object (its world-frame cloud, as the
// perception node would deliver it) and prints the grasps sorted by confidence: base position,
// quaternion (x y z w), width, confidence and the predicted qualities, then the timings.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>

#include <Eigen/Geometry>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/data/grasp_dataset.h"
#include "graspldm_ros/model/grasp_ldm.h"

namespace cli = graspldm_ros::core::cli;

int main(int argc, char** argv) {
  namespace m = graspldm_ros::model;
  namespace d = graspldm_ros::data;
  std::string model_dir, data_dir, object;
  int view = 0, threads = 1;
  m::SampleOptions options;
  std::string sampler = "ddim";
  cli::Parser cli(
      "sample_grasps",
      "Runs GraspLdm::generate on one partial view of a dataset object and prints the grasps "
      "sorted by confidence (position, quaternion x y z w, width, confidence, qualities).");
  cli.add("--model", model_dir, "model directory (model.yaml + weights.pt)", "DIR").required();
  cli.add("--data", data_dir, "dataset folder written by generate_dataset", "DATASET").required();
  cli.add("--object", object, "object name in the dataset's manifest", "NAME").required();
  cli.add("--view", view, "partial view index", 0);
  cli.add("--num", options.num_grasps, "grasps generated", 1);
  cli.add("--sampler", sampler, "sampler", "ddim|ddpm|vae");
  cli.add("--steps", options.steps, "denoising steps", 1);
  cli.seed(options.seed, "sampling seed");
  cli.jobs(threads, "torch threads").alias("--threads");
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  try {
    m::setNumThreads(threads);
    options.sampler = m::parseSampler(sampler);
    const auto manifest = d::DatasetManifest::read(data_dir);
    const auto it = std::find_if(manifest.objects.begin(), manifest.objects.end(),
                                 [&](const d::ManifestEntry& e) { return e.name == object; });
    if (it == manifest.objects.end())
      throw std::runtime_error("no object " + object + " in the manifest");
    const d::DatasetObject obj = d::readDatasetObject(data_dir + "/" + it->grasp_file, true);
    if (view < 0 || view >= static_cast<int>(obj.views.size()))
      throw std::runtime_error("object has " + std::to_string(obj.views.size()) + " views");
    const auto model = m::GraspLdm::load(model_dir);
    options.camera =
        obj.views[view].world_from_camera.translation();  // for a critic with view features
    m::GenerationResult r = model->generate(obj.views[view].points, options);
    std::sort(r.grasps.begin(), r.grasps.end(),
              [](const auto& a, const auto& b) { return a.confidence > b.confidence; });
    std::printf("# %s view %d (%d finite points), %s, world frame\n", object.c_str(), view,
                r.finite_points, sampler.c_str());
    std::printf("# x y z qx qy qz qw width confidence");
    for (const auto& n : m::qualityNames()) std::printf(" %s", n.c_str());
    std::printf("\n");
    for (const auto& g : r.grasps) {
      const Eigen::Quaterniond q(g.pose.linear());
      const Eigen::Vector3d t = g.pose.translation();
      std::printf("%.4f %.4f %.4f %.4f %.4f %.4f %.4f %.4f %.3f", t.x(), t.y(), t.z(), q.x(), q.y(),
                  q.z(), q.w(), g.width, g.confidence);
      for (const auto& n : m::qualityNames()) std::printf(" %.4g", g.qualities.at(n));
      std::printf("\n");
    }
    std::printf("# preprocess %.2f ms, encoder %.2f ms, sampling %.2f ms, decoder %.2f ms\n",
                r.preprocess_ms, r.encode_ms, r.sample_ms, r.decode_ms);
  } catch (const std::exception& e) {
    std::cerr << "sample_grasps: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
