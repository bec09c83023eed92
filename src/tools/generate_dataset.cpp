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
#include "graspldm_ros/core/cli_numbers.h"
#include "graspldm_ros/core/package_paths.h"

namespace {

const char* kUsage =
    "usage: generate_dataset --config FILE.yaml --out DIR [--jobs N] [--limit N] [--split S,...]\n"
    "                        [--no-stats]\n"
    "                        [--acronym FILE.h5 ... --mesh-root DIR [--max-grasps N]]\n"
    "                        [--package-dir DIR]\n"
    "  --config       dataset config (config/tools/dataset_panda.yaml, dataset_widowx.yaml, dataset_tiny.yaml)\n"
    "  --out          dataset folder: manifest.json, meshes/, grasps/, stats/\n"
    "  --jobs N       objects processed in parallel (default 1)\n"
    "  --limit N      only the first N objects of the library (a later run adds the rest)\n"
    "  --split S,...  only the objects of these splits (train, val, test), e.g. --split test for\n"
    "                 an evaluation set in minutes (a later run without it adds the rest)\n"
    "  --acronym F    re-label ACRONYM files instead of the library (repeatable; family 'acronym')\n"
    "  --mesh-root D  mesh root of the ACRONYM files (object/file is relative to it)\n"
    "  --max-grasps N keep the first N grasps of each ACRONYM file\n"
    "  --no-stats     skip stats/ at the end\n"
    "Objects whose grasps/<name>.h5 already reads back are skipped (resume after a kill).\n";

/// An integer option of at least `min`; a bad value ends the tool with its usage.
int toInt(const std::string& flag, const std::string& value, int min) {
  try {
    return graspldm_ros::core::cli::parseInt(flag, value, min);
  } catch (const graspldm_ros::core::cli::BadValue& e) {
    std::cerr << "generate_dataset: " << e.what() << "\n";
    std::exit(2);
  }
}

std::set<std::string> parseSplits(const std::string& value) {
  std::set<std::string> splits;
  std::stringstream in(value);
  for (std::string s; std::getline(in, s, ',');) {
    if (s != "train" && s != "val" && s != "test") {
      std::cerr << "generate_dataset: --split takes train, val and test, got '" << s << "'\n";
      std::exit(2);
    }
    splits.insert(s);
  }
  if (splits.empty()) {
    std::cerr << "generate_dataset: --split needs at least one of train, val, test\n";
    std::exit(2);
  }
  return splits;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace graspldm_ros::data;
  std::string config_path, out_dir, mesh_root, package_dir;  // "" = the package's share dir
  std::vector<std::string> acronym_files;
  RunOptions options;
  int max_grasps = -1;
  std::set<std::string> splits;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "generate_dataset: " << arg << " needs a value\n" << kUsage;
        std::exit(2);
      }
      return argv[++i];
    };
    if (arg == "--config") config_path = value();
    else if (arg == "--out") out_dir = value();
    else if (arg == "--jobs") options.jobs = toInt(arg, value(), 1);
    else if (arg == "--limit") options.limit = toInt(arg, value(), std::numeric_limits<int>::min());
    else if (arg == "--split") splits = parseSplits(value());
    else if (arg == "--acronym") acronym_files.push_back(value());
    else if (arg == "--mesh-root") mesh_root = value();
    else if (arg == "--max-grasps") max_grasps = toInt(arg, value(), std::numeric_limits<int>::min());
    else if (arg == "--package-dir") package_dir = value();
    else if (arg == "--no-stats") options.write_stats = false;
    else if (arg == "--help" || arg == "-h") {
      std::cout << kUsage;
      return 0;
    } else {
      std::cerr << "generate_dataset: unknown argument '" << arg << "'\n" << kUsage;
      return 2;
    }
  }
  if (config_path.empty() || out_dir.empty()) {
    std::cerr << "generate_dataset: --config and --out are required\n" << kUsage;
    return 2;
  }
  if (!acronym_files.empty() && mesh_root.empty()) {
    std::cerr << "generate_dataset: --acronym needs --mesh-root\n";
    return 2;
  }
  if (options.jobs < 1) {
    std::cerr << "generate_dataset: --jobs must be >= 1\n";
    return 2;
  }
  try {
    if (package_dir.empty()) package_dir = graspldm_ros::paths::packageDir();
    DatasetGenerator generator(DatasetConfig::fromYamlFile(config_path, package_dir), out_dir,
                               package_dir);
    std::vector<ObjectJob> jobs =
        acronym_files.empty() ? generator.libraryJobs()
                              : generator.acronymJobs(acronym_files, mesh_root, max_grasps);
    if (!splits.empty()) {
      std::vector<ObjectJob> kept;
      for (ObjectJob& job : jobs) {
        if (splits.count(job.split)) kept.push_back(std::move(job));
      }
      jobs = std::move(kept);
    }
    const RunSummary s = generator.run(jobs, options);
    std::cerr << "[generate_dataset] " << s.objects << " objects: " << s.generated
              << " generated, " << s.skipped << " already done, " << s.failed << " failed; "
              << s.grasps << " grasps, " << s.successes << " successes ("
              << (s.grasps ? 100.0 * s.successes / s.grasps : 0.0) << " %) in " << s.seconds
              << " s -> " << out_dir << "\n";
    for (const std::string& e : s.errors) std::cerr << "  failed: " << e << "\n";
    return s.failed == 0 && s.errors.empty() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "generate_dataset: " << e.what() << "\n";
    return 1;
  }
}
