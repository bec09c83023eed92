// One shard of a job that is split over several processes or cluster tasks (docs/cluster.md).
//
// Work items are assigned by a hash of their own key (an object's name, a file name, a seed),
// never by position or scheduling order, so shard k of N always gets the same items whatever
// else runs, and N shards together cover every item exactly once.
#ifndef GRASPLDM_ROS_CORE_SHARD_H
#define GRASPLDM_ROS_CORE_SHARD_H

#include <string>
#include <string_view>
#include <vector>

namespace graspldm_ros::core {

struct Shard {
  int index = 0;  ///< k in [0, count)
  int count = 1;  ///< N >= 1; 1 = all the work

  /// "K/N" (0 <= K < N), or "slurm": K and N from SLURM_ARRAY_TASK_ID and
  /// SLURM_ARRAY_TASK_COUNT of an array job whose indices are 0..N−1 (sbatch --array=0-(N-1)).
  /// Throws std::invalid_argument saying what is wrong.
  static Shard parse(const std::string& text);

  bool isWhole() const { return count == 1; }
  /// Whether the item with this key belongs to this shard.
  bool owns(std::string_view key) const;
  /// "K/N".
  std::string str() const;
};

/// What a shard's output folder holds (<dir>/shard.json): the shard and the keys of every work
/// item of the whole run in the order one run processes them, so that a merge can restore that
/// order and tell which items are missing without the run's config.
struct ShardRecord {
  Shard shard;
  std::vector<std::string> items;
};

/// Writes <dir>/shard.json atomically (creating dir). Throws std::runtime_error on I/O failure.
void writeShardRecord(const std::string& dir, const ShardRecord& record);
/// Reads <dir>/shard.json; throws std::runtime_error naming the file when it is missing ("not a
/// shard folder") or malformed.
ShardRecord readShardRecord(const std::string& dir);
/// Checks that `records` are the N different shards of one run (same N, same items, every index
/// 0..N−1 exactly once); `dirs` name them in the messages. Throws std::runtime_error saying what
/// is wrong ("shards missing: 2/3", "shard 1/3 given twice", "... come from different runs").
void checkShardSet(const std::vector<ShardRecord>& records, const std::vector<std::string>& dirs);
}  // namespace graspldm_ros::core

#endif  // GRASPLDM_ROS_CORE_SHARD_H
