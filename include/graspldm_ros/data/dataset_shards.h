// A grasp dataset built as N shards (separate processes or cluster tasks, docs/cluster.md) and
// merged into the folder one run would have written.
//
// A shard's folder is an ordinary dataset folder holding its share of the objects
// (core::Shard: by object name), plus <shard>/shard.json (core::ShardRecord): the shard and the
// whole run's object names in the order one run processes them, so that the merge writes the
// manifest in that order without re-reading the config.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "graspldm_ros/core/shard.h"

namespace graspldm_ros::data {

struct MergeSummary {
  std::size_t shards = 0;
  std::size_t objects = 0;  ///< in the merged manifest
  std::size_t linked = 0;   ///< files hard-linked (same file system) instead of copied
};

/// Merges shard folders into `out_dir`: checks that they come from one run (same config and
/// gripper, same object list, shard indices 0..N−1 each once) and that every object of the
/// list is finished in its shard; then hard-links (or copies) meshes/ and grasps/ into
/// out_dir, writes the manifest in the run's order and, with write_stats, stats/. Throws
/// AcronymError saying what is missing or inconsistent (e.g. "shard 2/3: 4 of 17 objects not
/// finished (run it again: it resumes)"); out_dir is left without a manifest then.
MergeSummary mergeDatasetShards(const std::vector<std::string>& shard_dirs,
                                const std::string& out_dir, bool write_stats = true);

/// Differences between two dataset folders (empty = same): the manifests' content, each
/// object's mesh file byte for byte and grasp file by HDF5 content (compareHdf5Files).
std::vector<std::string> compareDatasets(const std::string& a, const std::string& b,
                                         std::size_t max_differences = 20);

}  // namespace graspldm_ros::data
