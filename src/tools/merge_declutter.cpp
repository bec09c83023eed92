// merge_declutter: one benchmark folder from the shard folders of `declutter --shard K/N`
// (every round in one-run order, then summary.md / summary.csv / results.png), the folder one
// run would have written (docs/cluster.md).
#include <iostream>
#include <string>
#include <vector>

#include "graspldm_ros/clutter/declutter_results.h"
#include "graspldm_ros/core/cli.h"

namespace cli = graspldm_ros::core::cli;

int main(int argc, char** argv) {
  std::string out_dir;
  std::vector<std::string> shards;
  cli::Parser cli("merge_declutter",
                  "Joins the shard folders of declutter --shard K/N into one benchmark folder.");
  cli.footer(
      "Example:\n  merge_declutter --out results/pile results/pile.shard_0 results/pile.shard_1");
  cli.out(out_dir, "merged folder (started afresh)").required();
  cli.positionals("SHARD", shards, "the shard folders, all N of them");
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  try {
    const std::size_t n = graspldm_ros::clutter::mergeDeclutterShards(shards, out_dir);
    std::cerr << "[merge_declutter] " << shards.size() << " shards, " << n << " rounds -> "
              << out_dir << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "merge_declutter: " << e.what() << "\n";
    return 1;
  }
}
