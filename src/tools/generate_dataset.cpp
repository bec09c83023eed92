// generate_dataset: builds the grasp dataset of a config (objects, candidates, Bullet labels,
// partial views, stats), resuming where an earlier run stopped. The pipeline is in
// src/data/dataset_generator.cpp; this file only parses arguments.
#include <cstdlib>
#include <iostream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "data/dataset_generator.h"
#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/core/shard.h"
#include "graspldm_ros/data/dataset_shards.h"
#include "graspldm_ros/data/resumable_runner.h"

namespace cli = graspldm_ros::core::cli;

namespace {

std::set<std::string> parseSplits(const std::string& value) {
  std::set<std::string> splits;
  std::stringstream in(value);
  for (std::string s; std::getline(in, s, ',');) {
    if (s != "train" && s != "val" && s != "test") {
      throw cli::BadValue("--split: expected train, val or test, got '" + s + "'");
    }
    splits.insert(s);
  }
  if (splits.empty()) throw cli::BadValue("--split: needs at least one of train, val, test");
  return splits;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace graspldm_ros::data;
  std::string config_path, out_dir, mesh_root, package_dir;  // "" = the package's share dir
  std::string object_root;
  std::vector<std::string> acronym_files;
  RunOptions options;
  int max_grasps = -1;
  std::set<std::string> splits;
  graspldm_ros::core::Shard shard;
  cli::Parser cli(
      "generate_dataset",
      "Builds the grasp dataset of a config (objects, candidates, Bullet labels, partial views, "
      "stats), resuming where an earlier run stopped.");
  cli.footer(
      "Objects whose grasps/<name>.h5 already reads back are skipped (resume after a kill).");
  cli.config(
         config_path,
         "dataset config (config/tools/dataset_panda.yaml, dataset_widowx.yaml, dataset_tiny.yaml)")
      .required();
  cli.out(out_dir, "dataset folder: manifest.json, meshes/, grasps/, stats/").required();
  cli.jobs(options.jobs, "objects processed in parallel");
  cli.add("--limit", options.limit,
          "only the first N objects (library, then objects.meshes; a later run adds the rest; all "
          "when < 0)");
  cli.add(
      "--split", [&](const std::string& v) { splits = parseSplits(v); },
      "only the objects of these splits (train, val, test), e.g. test for an evaluation set in "
      "minutes",
      "S,...", "all");
  cli.add("--acronym", acronym_files,
          "re-label this ACRONYM file instead of the library (family 'acronym')", "FILE.h5");
  cli.add("--mesh-root", mesh_root,
          "mesh root of the ACRONYM files (object/file is relative to it)", "DIR");
  cli.add("--max-grasps", max_grasps,
          "keep the first N grasps of each ACRONYM file (all when < 0)");
  cli.add("--object-root", object_root,
          "root of the relative mesh paths of objects.meshes (replaces its root:)", "DIR");
  cli.add("--package-dir", package_dir,
          "package folder that relative paths of the config start from", "DIR");
  cli.flag("--no-stats", options.write_stats, "skip stats/ at the end", false);
  cli.shard(shard,
            "only this shard of the objects (by name; K/N with 0 <= K < N, or slurm: from the "
            "array task's SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT); merge the shard folders "
            "with merge_dataset (docs/cluster.md)");
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  if (!acronym_files.empty() && mesh_root.empty()) return cli.fail("--acronym needs --mesh-root");
  try {
    if (package_dir.empty()) package_dir = graspldm_ros::paths::packageDir();
    DatasetGenerator generator(DatasetConfig::fromYamlFile(config_path, package_dir, object_root),
                               out_dir, package_dir);
    std::vector<ObjectJob> jobs = acronym_files.empty()
                                      ? generator.datasetJobs()
                                      : generator.acronymJobs(acronym_files, mesh_root, max_grasps);
    if (!splits.empty()) {
      std::vector<ObjectJob> kept;
      for (ObjectJob& job : jobs) {
        if (splits.count(job.split)) kept.push_back(std::move(job));
      }
      jobs = std::move(kept);
    }
    jobs = takeShard(std::move(jobs), options.limit, shard, out_dir, "generate_dataset", std::cerr);
    const RunSummary s = generator.run(jobs, options);
    std::cerr << "[generate_dataset] " << s.objects << " objects: " << s.generated << " generated, "
              << s.skipped << " already done, " << s.failed << " failed; " << s.grasps
              << " grasps, " << s.successes << " successes ("
              << (s.grasps ? 100.0 * s.successes / s.grasps : 0.0) << " %) in " << s.seconds
              << " s -> " << out_dir << "\n";
    for (const std::string& e : s.errors) std::cerr << "  failed: " << e << "\n";
    return s.failed == 0 && s.errors.empty() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "generate_dataset: " << e.what() << "\n";
    return 1;
  }
}
