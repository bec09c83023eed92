// Files of a declutter benchmark in one folder, written incrementally so that a killed run
// resumes where it stopped:
//   attempts.csv  one row per executed grasp (round key, index, success, reason, object, ...)
//   rounds.csv    one row per finished round (key, scene seed, objects placed, attempts,
//                 successes, end reason, times) — a round counts as done once its row is here;
//   summary.md    the IGD Table 1 layout (clutter::ResultsTable) plus per-seed GSR / DR;
//   summary.csv   the same table as numbers;
//   results.png   bar chart of GSR / DR per method (noise).
// A round's attempts are written just before its round row; attempts of a round without a row
// (the run was killed in between) are dropped when the folder is opened again. ROS-free.
#pragma once

#include <memory>
#include <set>
#include <string>
#include <vector>

#include "graspldm_ros/clutter/declutter_metrics.h"

namespace graspldm_ros::report {
class CsvWriter;
}

namespace graspldm_ros::clutter {

class DeclutterResults {
 public:
  /// Opens (creates) `dir`. resume = true keeps and reads what is there; false starts afresh.
  /// Throws std::runtime_error for unreadable or mismatching files.
  DeclutterResults(const std::string& dir, bool resume = true);
  ~DeclutterResults();

  bool finished(const RoundKey& key) const { return done_.count(key) > 0; }
  /// Every round recorded in the folder (from earlier runs and this one), in file order.
  const std::vector<RoundRecord>& rounds() const { return rounds_; }

  /// Appends a finished round (its attempts, then its row).
  void append(const RoundRecord& round);
  /// Rewrites summary.md, summary.csv and results.png from rounds().
  void writeSummary(const std::string& reference_noise = "dex") const;

  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  std::vector<RoundRecord> rounds_;
  std::set<RoundKey> done_;
  std::unique_ptr<report::CsvWriter> attempts_, rounds_csv_;
};

/// Joins the folders of `declutter --shard K/N` runs (each with its shard.json, core::ShardRecord
/// of the run's round keys) into `out_dir`, started afresh: every round in the order one run
/// records them, then the summary. Throws std::runtime_error naming the shards and rounds that
/// are missing (a shard still running or killed: run it again, it resumes) or a set of folders
/// that is not the N shards of one run. Returns the number of rounds.
std::size_t mergeDeclutterShards(const std::vector<std::string>& shard_dirs,
                                 const std::string& out_dir);

}  // namespace graspldm_ros::clutter
