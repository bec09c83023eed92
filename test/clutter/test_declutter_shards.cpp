// declutter --shard K/N and merge_declutter: two shard runs of the baseline joined give the rounds
// and attempts of one run (same rows apart from wall-clock times, same order), and a shard that
// did not finish stops the merge with its name.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "../support/temp_dir.h"
#include "graspldm_ros/clutter/declutter_results.h"
#include "graspldm_ros/clutter/declutter_runner.h"
#include "graspldm_ros/report/csv.h"

namespace graspldm_ros::clutter {
namespace {

DeclutterConfig twoSceneConfig(const std::string& out) {
  DeclutterConfig c;
  c.scenes = {"packed", "pile"};
  c.noises = {"none"};
  c.seeds = {0, 1};
  c.rounds = 1;
  c.num_objects = 2;
  c.urdf_dir = GRASPLDM_URDF_DIR;
  c.shape_cache_dir = "none";
  c.out_dir = out;
  return c;
}

/// The CSV without its wall-clock columns (they differ between any two runs).
std::vector<std::vector<std::string>> withoutTimes(const std::string& path) {
  const report::CsvTable t = report::readCsv(path);
  std::set<std::size_t> drop;
  for (const char* name : {"wall_time", "planning_ms"}) {
    for (std::size_t i = 0; i < t.header.size(); ++i) {
      if (t.header[i] == name) drop.insert(i);
    }
  }
  std::vector<std::vector<std::string>> rows;
  for (const auto& row : t.rows) {
    std::vector<std::string> kept;
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (!drop.count(i)) kept.push_back(row[i]);
    }
    rows.push_back(kept);
  }
  return rows;
}

TEST(DeclutterShards, TwoShardsJoinedEqualOneRun) {
  test_support::TempDir dir("declutter_shards");
  const std::string one = dir.file("one"), merged = dir.file("merged");
  TopDownBaseline baseline;
  {
    DeclutterRunner runner(twoSceneConfig(one), baseline);
    ASSERT_EQ(runner.run().size(), 4u);
  }
  std::vector<std::string> shards;
  std::size_t ran = 0;
  for (int k = 0; k < 2; ++k) {
    shards.push_back(dir.file("shard_" + std::to_string(k)));
    DeclutterConfig c = twoSceneConfig(shards.back());
    c.shard = core::Shard{k, 2};
    DeclutterRunner runner(c, baseline);
    core::ShardRecord record{c.shard, {}};
    for (const RoundKey& key : runner.roundKeys()) {
      record.items.push_back(DeclutterRunner::shardKey(key));
    }
    core::writeShardRecord(c.out_dir, record);
    if (k == 1) {
      // Shard 1 "crashes" before running: the merge names it.
      EXPECT_THROW(
          {
            try {
              mergeDeclutterShards(shards, merged);
            } catch (const std::runtime_error& e) {
              EXPECT_NE(std::string(e.what()).find("shard 1/2"), std::string::npos) << e.what();
              throw;
            }
          },
          std::runtime_error);
    }
    ran += runner.run().size();
  }
  EXPECT_EQ(ran, 4u);  // every round in exactly one shard

  EXPECT_EQ(mergeDeclutterShards(shards, merged), 4u);
  for (const char* file : {"rounds.csv", "attempts.csv"}) {
    SCOPED_TRACE(file);
    EXPECT_EQ(withoutTimes(merged + "/" + file), withoutTimes(one + "/" + file));
  }
  EXPECT_TRUE(std::filesystem::exists(merged + "/summary.md"));
  EXPECT_THROW(mergeDeclutterShards({shards[0]}, merged), std::runtime_error);  // 1/2 missing
}

}  // namespace
}  // namespace graspldm_ros::clutter
