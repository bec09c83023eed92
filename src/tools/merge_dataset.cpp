// merge_dataset: one dataset folder from the shards of `generate_dataset --shard K/N`, the same
// folder one run would have written; or, with --compare, whether two dataset folders hold the
// same data (docs/cluster.md).
#include <iostream>
#include <string>
#include <vector>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/data/acronym_file.h"
#include "graspldm_ros/data/dataset_shards.h"

namespace cli = graspldm_ros::core::cli;

int main(int argc, char** argv) {
  using namespace graspldm_ros::data;
  std::string out_dir;
  std::vector<std::string> folders;
  bool compare = false, stats = true;
  cli::Parser cli("merge_dataset",
                  "Merges the shard folders of generate_dataset --shard K/N into one dataset "
                  "(manifest in the one-run order, meshes/ and grasps/ hard-linked or copied, "
                  "stats/), or compares two dataset folders.");
  cli.footer(
      "Examples:\n"
      "  merge_dataset --out data/full data/shard_0 data/shard_1 data/shard_2\n"
      "  merge_dataset --compare data/full data/one_machine_run   # exit 0: same data");
  cli.out(out_dir, "merged dataset folder");
  cli.flag("--compare", compare,
           "compare two dataset folders (manifest, meshes, HDF5 content) instead of merging");
  cli.flag("--no-stats", stats, "skip stats/ in the merged folder", false);
  cli.positionals("FOLDER", folders, "shard folders to merge, or the two folders to --compare");
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  try {
    if (compare) {
      if (folders.size() != 2) return cli.fail("--compare needs exactly two folders");
      const std::vector<std::string> diff = compareDatasets(folders[0], folders[1]);
      for (const std::string& d : diff) std::cout << "differs: " << d << "\n";
      std::cout << (diff.empty() ? "same data" : "datasets differ") << ": " << folders[0] << " and "
                << folders[1] << "\n";
      return diff.empty() ? 0 : 1;
    }
    if (out_dir.empty()) return cli.fail("--out is required to merge");
    const MergeSummary s = mergeDatasetShards(folders, out_dir, stats);
    std::cerr << "[merge_dataset] " << s.shards << " shards, " << s.objects << " objects -> "
              << out_dir << " (" << s.linked << " files hard-linked, the rest copied)\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "merge_dataset: " << e.what() << "\n";
    return 1;
  }
}
