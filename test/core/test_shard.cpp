// core::Shard: parsing (K/N, slurm), and that N shards split any set of keys into N disjoint
// parts that cover it, independently of order.
#include "graspldm_ros/core/shard.h"

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "graspldm_ros/core/hashing.h"

namespace graspldm_ros::core {
namespace {

TEST(Shard, ParsesKOfN) {
  const Shard s = Shard::parse("2/5");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 5);
  EXPECT_EQ(s.str(), "2/5");
  EXPECT_TRUE(Shard::parse("0/1").isWhole());
  for (const char* bad : {"5/5", "-1/3", "1", "a/b", "1/0", "/3", "1/", "1/3/4", " 1/3"}) {
    EXPECT_THROW(Shard::parse(bad), std::invalid_argument) << bad;
  }
}

TEST(Shard, ReadsTheSlurmArrayTask) {
  ::setenv("SLURM_ARRAY_TASK_ID", "3", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "4", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "0", 1);
  EXPECT_EQ(Shard::parse("slurm").str(), "3/4");
  ::setenv("SLURM_ARRAY_TASK_MIN", "1", 1);  // --array=1-4 would leave shard 0 out
  EXPECT_THROW(Shard::parse("slurm"), std::invalid_argument);
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  ::unsetenv("SLURM_ARRAY_TASK_MIN");
  try {
    Shard::parse("slurm");
    FAIL() << "no array task";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SLURM_ARRAY_TASK_ID"), std::string::npos);
  }
}

TEST(Shard, SplitsEveryKeyIntoExactlyOneShard) {
  std::vector<std::string> names;
  for (int i = 0; i < 3000; ++i) names.push_back("mug_" + std::to_string(100000 + i));
  for (int n : {1, 2, 3, 7}) {
    std::vector<int> sizes(n, 0);
    for (const std::string& name : names) {
      int owners = 0;
      for (int k = 0; k < n; ++k) {
        if (Shard{k, n}.owns(name)) ++owners, ++sizes[k];
      }
      EXPECT_EQ(owners, 1) << name << " in " << n << " shards";
    }
    for (int k = 0; k < n; ++k) {  // balanced to a few standard deviations
      EXPECT_NEAR(sizes[k], 3000.0 / n, 4.0 * std::sqrt(3000.0 / n)) << k << "/" << n;
    }
  }
}

TEST(Hashing, Fnv1aAndSplitmixKnownValues) {
  // FNV-1a 64 test vectors (Fowler / Noll / Vo) and splitmix64's first output for seed 0.
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ull);
  EXPECT_EQ(splitmix64(0), 0xe220a8397b1dcdafull);
}

}  // namespace
}  // namespace graspldm_ros::core
