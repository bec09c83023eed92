// generate_dataset --shard K/N and merge_dataset through the real CLI on
// config/tools/dataset_tiny.yaml: three shards merged hold exactly the data of one run (HDF5
// content, meshes, manifest), an unfinished or missing shard stops the merge with its name, and
// the comparison itself notices a single changed value.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "data/dataset_generator.h"
#include "graspldm_ros/data/dataset_shards.h"
#include "graspldm_ros/data/hdf5_compare.h"
#include "../support/temp_dir.h"

namespace graspldm_ros::data {
namespace {

namespace fs = std::filesystem;
using test_support::TempDir;

const std::string kTinyConfig =
    std::string(GRASPLDM_PACKAGE_DIR) + "/config/tools/dataset_tiny.yaml";

int generate(const std::string& args) {
  const std::string cmd = std::string(GRASPLDM_GENERATE_DATASET) + " --config " + kTinyConfig +
                          " " + args + " 2>/dev/null";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string mergeError(const std::vector<std::string>& shards, const std::string& out) {
  try {
    mergeDatasetShards(shards, out, /*write_stats=*/false);
  } catch (const AcronymError& e) {
    return e.what();
  }
  return "";
}

TEST(DatasetShards, ThreeShardsMergedEqualOneRun) {
  TempDir dir;
  const fs::path one = dir.path() / "one", merged = dir.path() / "merged";
  ASSERT_EQ(generate("--out " + one.string() + " --jobs 2"), 0);
  std::vector<std::string> shards;
  std::size_t owned = 0;
  for (int k = 0; k < 3; ++k) {
    shards.push_back((dir.path() / ("shard_" + std::to_string(k))).string());
    ASSERT_EQ(
        generate("--out " + shards.back() + " --shard " + std::to_string(k) + "/3 --no-stats"), 0);
    const core::ShardRecord record = core::readShardRecord(shards.back());
    EXPECT_EQ(record.shard.index, k);
    EXPECT_EQ(record.items.size(), DatasetManifest::read(one.string()).objects.size());
    owned += DatasetManifest::read(shards.back()).objects.size();
  }
  EXPECT_EQ(owned, DatasetManifest::read(one.string()).objects.size());  // each object once

  // A shard that lost an object (a crash before its file was complete) stops the merge...
  const DatasetManifest first = DatasetManifest::read(shards[0]);
  ASSERT_FALSE(first.objects.empty());
  const ManifestEntry lost = first.objects.front();
  fs::remove(fs::path(shards[0]) / lost.grasp_file);
  DatasetManifest without = first;
  without.objects.erase(without.objects.begin());
  without.write(shards[0]);
  const std::string error = mergeError(shards, merged.string());
  EXPECT_NE(error.find("shard 0/3"), std::string::npos) << error;
  EXPECT_NE(error.find(lost.name), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(merged / "manifest.json"));
  // ... and running that shard again redoes only what is missing.
  ASSERT_EQ(generate("--out " + shards[0] + " --shard 0/3 --no-stats"), 0);

  const MergeSummary s = mergeDatasetShards(shards, merged.string());
  EXPECT_EQ(s.shards, 3u);
  EXPECT_EQ(s.objects, DatasetManifest::read(one.string()).objects.size());
  EXPECT_EQ(compareDatasets(merged.string(), one.string()), std::vector<std::string>{});
  EXPECT_TRUE(fs::exists(merged / "stats/objects.csv"));

  // The comparison is not blind: one transform moved by 1 µm is found and named.
  const fs::path changed = dir.path() / "changed.h5";
  fs::copy_file(one / lost.grasp_file, changed);
  DatasetObject object = readDatasetObject(changed.string());
  object.grasps.transforms[0](0, 3) += 1e-6;
  writeDatasetObject(changed.string(), object);
  const std::vector<std::string> diff =
      compareHdf5Files((one / lost.grasp_file).string(), changed.string());
  ASSERT_EQ(diff.size(), 1u);
  EXPECT_NE(diff[0].find("/grasps/transforms"), std::string::npos) << diff[0];
  EXPECT_TRUE(compareHdf5Files(changed.string(), changed.string()).empty());

  // Missing, repeated and foreign shards are refused with what is wrong.
  EXPECT_NE(mergeError({shards[0], shards[1]}, merged.string()).find("shards missing: 2/3"),
            std::string::npos);
  EXPECT_NE(mergeError({shards[0], shards[0], shards[1]}, merged.string()).find("given twice"),
            std::string::npos);
  const std::string halves = (dir.path() / "half_0").string();
  ASSERT_EQ(generate("--out " + halves + " --shard 0/2 --no-stats --limit 1"), 0);
  EXPECT_NE(mergeError({shards[0], halves}, merged.string()).find("shard 0/2"), std::string::npos);
  EXPECT_NE(mergeError({one.string()}, merged.string()).find("not a shard folder"),
            std::string::npos);
  EXPECT_EQ(generate("--out " + halves + " --shard 2/2"), 2);  // a usage error
}

}  // namespace
}  // namespace graspldm_ros::data
