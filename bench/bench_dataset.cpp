// bench_dataset: how fast the dataset pipeline runs on one core, stage by stage, on library
// objects of a dataset config (default config/tools/dataset_panda.yaml, the first object of each
// family, up to --objects). Prints a table: per stage the time per object and the throughput,
// the resulting objects/min and labelled grasps/s, and the time the whole config would take
// (sampling and labelling scaled from --grasps to the config's grasps_per_object).
//
//   bench_dataset [--config FILE] [--objects N] [--grasps N]
#include <stdlib.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <set>
#include <string>

#include "data/dataset_generator.h"
#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/core/package_paths.h"

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
}  // namespace

int main(int argc, char** argv) {
  using namespace graspldm_ros;
  using namespace graspldm_ros::data;
  namespace paths = graspldm_ros::paths;
  const std::string package_dir = paths::packageDir();
  std::string config_path = package_dir + "/config/tools/dataset_panda.yaml";
  int num_objects = 13, grasps = 200;
  core::cli::Parser cli(
      "bench_dataset",
      "Objects/min and labelled grasps/s of each dataset stage on one core, one object "
      "per family (printed table).");
  cli.config(config_path, "dataset config");
  cli.add("--objects", num_objects, "objects timed (one per family)", 1);
  cli.add("--grasps", grasps, "candidates per object (the config's when 0)", 0);
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  DatasetConfig config = DatasetConfig::fromYamlFile(config_path, package_dir);
  const int config_grasps = config.sampling.num_grasps;
  if (grasps > 0) config.sampling.num_grasps = grasps;
  // A fresh output folder, so no decomposition comes from an earlier run's cache.
  std::string tmp = (std::filesystem::temp_directory_path() / "bench_dataset_XXXXXX").string();
  if (::mkdtemp(tmp.data()) == nullptr) {
    std::cerr << "bench_dataset: cannot create a temporary folder\n";
    return 1;
  }
  DatasetGenerator generator(config, tmp, package_dir);

  // One object per family, in library order, until num_objects.
  std::vector<ObjectJob> jobs;
  std::set<std::string> families;
  for (ObjectJob& job : generator.libraryJobs()) {
    if (static_cast<int>(jobs.size()) >= num_objects) break;
    if (families.insert(job.family).second) jobs.push_back(std::move(job));
  }

  std::printf("bench_dataset: %s, %d grasps/object, %d views/object, physics %s, 1 thread\n",
              config_path.c_str(), config.sampling.num_grasps, config.views.count,
              config.labelling.physics ? "on" : "off");
  std::printf("%-18s %7s %9s %9s %9s %9s %9s %8s %8s\n", "object", "grasps", "build s", "model s",
              "sample s", "label s", "views s", "trials", "success");
  double t_build = 0, t_mesh = 0, t_sample = 0, t_label = 0, t_views = 0;
  std::size_t total_grasps = 0, total_trials = 0, total_views = 0;
  for (const ObjectJob& job : jobs) {
    const std::uint64_t seed = seedFromName(job.name, config.seed);
    auto t = Clock::now();
    const core::Mesh mesh = job.build_mesh();
    const double db = since(t);
    t = Clock::now();
    evaluator::GraspEvaluator evaluator = generator.makeEvaluator();
    const auto model = evaluator.addObject(job.name, mesh);
    const double dm = since(t);
    t = Clock::now();
    const auto candidates = generator.sample(mesh, *model->contacts, subSeed(seed, 1));
    const double ds = since(t);
    std::vector<core::Grasp> g;
    AcronymGrasps out;
    for (const auto& c : candidates) {
      g.push_back(c.grasp);
      out.transforms.push_back(c.grasp.pose.matrix());
    }
    t = Clock::now();
    const std::size_t trials =
        generator.label(evaluator, *model, g, config.labelling.with_table, out);
    const double dl = since(t);
    t = Clock::now();
    const auto views = generator.renderViews(mesh, subSeed(seed, 2));
    const double dv = since(t);
    const std::size_t successes = out.successes(kBulletGroup);
    std::printf("%-18s %7zu %9.3f %9.3f %9.3f %9.3f %9.3f %8zu %7.1f%%\n", job.name.c_str(),
                g.size(), db, dm, ds, dl, dv, trials,
                g.empty() ? 0.0 : 100.0 * successes / g.size());
    t_build += db;
    t_mesh += dm;
    t_sample += ds;
    t_label += dl;
    t_views += dv;
    total_grasps += g.size();
    total_trials += trials;
    total_views += views.size();
  }
  const double n = static_cast<double>(jobs.size());
  const double total = t_build + t_mesh + t_sample + t_label + t_views;
  std::printf("\n%-28s %12s %14s\n", "stage", "s/object", "throughput");
  std::printf("%-28s %12.3f %10.1f obj/s\n", "object mesh (library)", t_build / n, n / t_build);
  std::printf("%-28s %12.3f %10.1f obj/s\n", "BVH + Bullet shapes", t_mesh / n, n / t_mesh);
  std::printf("%-28s %12.3f %10.0f grasps/s\n", "sampling (incl. FCL)", t_sample / n,
              total_grasps / t_sample);
  std::printf("%-28s %12.3f %10.1f grasps/s (%.1f trials/s)\n", "labelling", t_label / n,
              total_grasps / t_label, total_trials / t_label);
  std::printf("%-28s %12.3f %10.1f views/s\n", "views", t_views / n, total_views / t_views);
  std::printf("%-28s %12.3f %10.2f obj/min, %.1f labelled grasps/s\n", "total (1 core)", total / n,
              60.0 * n / total, total_grasps / total);
  const std::size_t objects = generator.libraryJobs().size();
  const double scale = static_cast<double>(config_grasps) / config.sampling.num_grasps;
  const double per_object = (t_build + t_mesh + t_views) / n + (t_sample + t_label) / n * scale;
  std::printf(
      "whole config: %zu objects x %d grasps -> %.1f s/object, %.1f min on 1 core, "
      "%.1f min with --jobs 2 on 2 free cores\n",
      objects, config_grasps, per_object, objects * per_object / 60.0,
      objects * per_object / 120.0);
  std::error_code ec;
  std::filesystem::remove_all(tmp, ec);
  return 0;
}
