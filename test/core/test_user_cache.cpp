#include "graspldm_ros/core/user_cache.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace {

using graspldm_ros::core::resolveCacheDir;
using graspldm_ros::core::userCacheDir;

/// Sets (or unsets, for nullptr) an environment variable for one test and restores it after.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    if (value)
      ::setenv(name, value, 1);
    else
      ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (had_)
      ::setenv(name_, old_.c_str(), 1);
    else
      ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

TEST(UserCache, TheVariablesAreTriedInOrder) {
  ScopedEnv home("HOME", "/home/u"), xdg("XDG_CACHE_HOME", nullptr),
      own("GRASPLDM_CACHE_DIR", nullptr);
  EXPECT_EQ(userCacheDir("shapes"), "/home/u/.cache/graspldm_ros/shapes");
  {
    ScopedEnv x("XDG_CACHE_HOME", "/var/cache/u");
    EXPECT_EQ(userCacheDir("shapes"), "/var/cache/u/graspldm_ros/shapes");
    ScopedEnv o("GRASPLDM_CACHE_DIR", "/tmp/run7");
    EXPECT_EQ(userCacheDir("shapes"), "/tmp/run7/shapes");
    EXPECT_EQ(userCacheDir(), "/tmp/run7");
  }
  ScopedEnv no_home("HOME", nullptr);
  EXPECT_EQ(userCacheDir("shapes"), "");
}

TEST(UserCache, AutoNoneAndAFolder) {
  ScopedEnv own("GRASPLDM_CACHE_DIR", "/tmp/run7");
  EXPECT_EQ(resolveCacheDir("auto", "shapes"), "/tmp/run7/shapes");
  EXPECT_EQ(resolveCacheDir("none", "shapes"), "");
  EXPECT_EQ(resolveCacheDir("", "shapes"), "");
  EXPECT_EQ(resolveCacheDir("/data/hulls", "shapes"), "/data/hulls");
}

}  // namespace
