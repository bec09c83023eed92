// generate_planar_dataset: the planar (top-down) grasp dataset of a config: depth images of one
// object on the table, labelled by Bullet grasp trials, resuming where an earlier run stopped.
// The pipeline is in src/planar/planar_dataset_generator.cpp; this file only parses arguments.
#include <iostream>
#include <string>
#include <vector>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/core/shard.h"
#include "graspldm_ros/data/resumable_runner.h"
#include "graspldm_ros/planar/planar_dataset_generator.h"

namespace cli = graspldm_ros::core::cli;

int main(int argc, char** argv) {
  using namespace graspldm_ros::planar;
  std::string config_path, out_dir, object_root, package_dir;
  PlanarRunOptions options;
  graspldm_ros::core::Shard shard;
  cli::Parser cli("generate_planar_dataset",
                  "Builds the planar grasp dataset of a config: top-down depth images of one "
                  "object on the table, labelled by Bullet grasp trials (docs/planar.md).");
  cli.footer(
      "Objects whose scenes/<name>.h5 already reads back are skipped (resume after a kill).");
  cli.config(config_path,
             "planar dataset config (config/tools/planar_panda.yaml, planar_tiny.yaml)")
      .required();
  cli.out(out_dir, "dataset folder: manifest.json, meshes/, scenes/").required();
  cli.jobs(options.jobs, "objects processed in parallel");
  cli.add("--limit", options.limit,
          "only the first N objects (library, then objects.meshes; all when < 0)");
  cli.add("--object-root", object_root,
          "root of the relative mesh paths of objects.meshes (replaces its root:)", "DIR");
  cli.add("--package-dir", package_dir,
          "package folder that relative paths of the config start from", "DIR");
  cli.shard(shard,
            "only this shard of the objects (by name; K/N with 0 <= K < N, or slurm: from the "
            "array task's SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT); <out>/shard.json lists "
            "the run's objects (docs/cluster.md)");
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  try {
    if (package_dir.empty()) package_dir = graspldm_ros::paths::packageDir();
    PlanarDatasetGenerator generator(
        PlanarDatasetConfig::fromYamlFile(config_path, package_dir, object_root), out_dir,
        package_dir);
    const std::vector<PlanarObjectJob> jobs = graspldm_ros::data::takeShard(
        generator.jobs(), options.limit, shard, out_dir, "generate_planar_dataset", std::cerr);
    const PlanarRunSummary s = generator.run(jobs, options);
    std::cerr << "[generate_planar_dataset] " << s.objects << " objects: " << s.generated
              << " generated, " << s.skipped << " already done, " << s.failed << " failed in "
              << s.seconds << " s -> " << out_dir << "\n"
              << s.describe();
    for (const std::string& e : s.errors) std::cerr << "  failed: " << e << "\n";
    return s.failed == 0 && s.errors.empty() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "generate_planar_dataset: " << e.what() << "\n";
    return 1;
  }
}
