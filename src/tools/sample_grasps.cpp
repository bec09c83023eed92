// sample_grasps --model MODEL_DIR --data DATASET_DIR --object NAME [--view K] [--num N]
//               [--sampler ddim|ddpm|vae] [--steps K] [--seed S]
//
// Runs GraspLdm::generate on one partial view of a dataset object (its world-frame cloud, as the
// perception node would deliver it) and prints the grasps sorted by confidence: base position,
// quaternion (x y z w), width, confidence and the predicted qualities, then the timings.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>

#include <Eigen/Geometry>

#include "graspldm_ros/core/cli_numbers.h"
#include "graspldm_ros/data/grasp_dataset.h"
#include "graspldm_ros/model/grasp_ldm.h"

int main(int argc, char** argv) {
  namespace m = graspldm_ros::model;
  namespace d = graspldm_ros::data;
  std::string model_dir, data_dir, object;
  int view = 0, threads = 1;
  m::SampleOptions options;
  std::string sampler = "ddim";
  namespace cli = graspldm_ros::core::cli;
  const char* usage =
      "usage: sample_grasps --model DIR --data DATASET --object NAME [--view K] [--num N]"
      " [--sampler ddim|ddpm|vae] [--steps K] [--seed S] [--threads N]\n";
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--help" || a == "-h") {
        std::cout << usage;
        return 0;
      }
      if (i + 1 >= argc) {
        std::cerr << a << " needs a value\n";
        return 2;
      }
      const std::string v = argv[++i];
      if (a == "--model") model_dir = v;
      else if (a == "--data") data_dir = v;
      else if (a == "--object") object = v;
      else if (a == "--view") view = cli::parseInt(a, v, 0);
      else if (a == "--num") options.num_grasps = cli::parseInt(a, v, 1);
      else if (a == "--sampler") sampler = v;
      else if (a == "--steps") options.steps = cli::parseInt(a, v, 1);
      else if (a == "--seed") options.seed = cli::parseUint64(a, v);
      else if (a == "--threads") threads = cli::parseInt(a, v, 1);
      else {
        std::cerr << "unknown argument " << a << "\n";
        return 2;
      }
    }
  } catch (const cli::BadValue& e) {
    std::cerr << "sample_grasps: " << e.what() << "\n";
    return 2;
  }
  if (model_dir.empty() || data_dir.empty() || object.empty()) {
    std::cerr << usage;
    return 2;
  }
  try {
    m::setNumThreads(threads);
    options.sampler = m::parseSampler(sampler);
    const auto manifest = d::DatasetManifest::read(data_dir);
    const auto it = std::find_if(manifest.objects.begin(), manifest.objects.end(),
                                 [&](const d::ManifestEntry& e) { return e.name == object; });
    if (it == manifest.objects.end()) throw std::runtime_error("no object " + object + " in the manifest");
    const d::DatasetObject obj = d::readDatasetObject(data_dir + "/" + it->grasp_file, true);
    if (view < 0 || view >= static_cast<int>(obj.views.size()))
      throw std::runtime_error("object has " + std::to_string(obj.views.size()) + " views");
    const auto model = m::GraspLdm::load(model_dir);
    options.camera = obj.views[view].world_from_camera.translation();  // for a critic with view features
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
