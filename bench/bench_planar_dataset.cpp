// bench_planar_dataset: what one image of the planar dataset costs, stage by stage, on one
// core: one library object per family of a planar config (default
// config/tools/planar_panda.yaml), processed end to end. Prints one row per object (labels,
// successes and outcomes per image, CPU s per image) and the stage totals, then the time the
// whole config would take with --jobs 2.
//
//   bench_planar_dataset [--config FILE] [--objects N]
#include <stdlib.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <set>
#include <string>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/planar/planar_dataset_generator.h"

int main(int argc, char** argv) {
  using namespace graspldm_ros;
  using namespace graspldm_ros::planar;
  const std::string package_dir = paths::packageDir();
  std::string config_path = package_dir + "/config/tools/planar_panda.yaml";
  int num_objects = 20;
  core::cli::Parser cli("bench_planar_dataset",
                        "CPU time per image of each planar dataset stage on one core, one object "
                        "per family (printed table).");
  cli.config(config_path, "planar dataset config");
  cli.add("--objects", num_objects, "objects timed (one per family)", 1);
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  std::string tmp =
      (std::filesystem::temp_directory_path() / "bench_planar_dataset_XXXXXX").string();
  if (::mkdtemp(tmp.data()) == nullptr) {
    std::cerr << "bench_planar_dataset: cannot create a temporary folder\n";
    return 1;
  }
  const PlanarDatasetConfig config = PlanarDatasetConfig::fromYamlFile(config_path, package_dir);
  PlanarDatasetGenerator generator(config, tmp, package_dir);
  std::vector<PlanarObjectJob> jobs;
  std::set<std::string> families;
  const std::vector<PlanarObjectJob> all = generator.jobs();
  for (const PlanarObjectJob& job : all) {
    if (static_cast<int>(jobs.size()) >= num_objects) break;
    if (families.insert(job.family).second) jobs.push_back(job);
  }
  std::printf("%-20s %8s %8s %6s %6s %6s %6s %8s %8s\n", "object", "labels/i", "succ/i", "coll",
              "air", "slip", "inval", "ms/trial", "s/image");
  PlanarStageTimes total;
  std::size_t images = 0, successes = 0, labels = 0, simulated = 0;
  for (const PlanarObjectJob& job : jobs) {
    const PlanarObjectResult r = generator.processObject(job);
    const double k = std::max(1, r.entry.num_scenes);
    std::printf("%-20s %8.1f %8.1f %6zu %6zu %6zu %6zu %8.1f %8.2f\n", job.name.c_str(),
                r.entry.num_trials / k, r.entry.num_successes / k, r.outcomes[1], r.outcomes[2],
                r.outcomes[3], r.outcomes[4],
                r.simulated ? 1000.0 * r.times.trials / r.simulated : 0.0, r.times.total() / k);
    std::fflush(stdout);
    total += r.times;
    images += static_cast<std::size_t>(r.entry.num_scenes);
    successes += static_cast<std::size_t>(r.entry.num_successes);
    labels += static_cast<std::size_t>(r.entry.num_trials);
    simulated += r.simulated;
  }
  const double n = std::max<double>(1.0, static_cast<double>(images));
  std::printf(
      "\nstage (CPU s per image)   mesh+scene %.3f  render %.3f  candidates %.3f  "
      "FCL-only labels %.3f  Bullet %.3f  writing %.3f  total %.3f\n",
      total.mesh / n, total.render / n, total.candidates / n, total.prefilter / n, total.trials / n,
      total.writing / n, total.total() / n);
  std::printf(
      "images %zu: %.1f labels and %.1f successes per image (%.1f %%), %.1f ms per "
      "Bullet trial\n",
      images, labels / n, successes / n, labels ? 100.0 * successes / labels : 0.0,
      simulated ? 1000.0 * total.trials / simulated : 0.0);
  const double config_images = static_cast<double>(all.size()) * config.scenes.per_object;
  std::printf("whole config: %zu objects, %.0f images -> %.1f min with --jobs 2 (%.1f CPU h)\n",
              all.size(), config_images, config_images * total.total() / n / 2.0 / 60.0,
              config_images * total.total() / n / 3600.0);
  std::error_code ec;
  std::filesystem::remove_all(tmp, ec);
  return 0;
}
