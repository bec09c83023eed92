#include "graspldm_ros/core/user_cache.h"

#include <cstdlib>

namespace graspldm_ros::core {
namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::string(v) : std::string();
}

}  // namespace

std::string userCacheDir(const std::string& sub) {
  std::string base = env("GRASPLDM_CACHE_DIR");
  if (base.empty() && !env("XDG_CACHE_HOME").empty())
    base = env("XDG_CACHE_HOME") + "/graspldm_ros";
  if (base.empty() && !env("HOME").empty()) base = env("HOME") + "/.cache/graspldm_ros";
  if (base.empty()) return base;
  return sub.empty() ? base : base + "/" + sub;
}

std::string resolveCacheDir(const std::string& value, const std::string& sub) {
  if (value == "auto") return userCacheDir(sub);
  if (value == "none") return "";
  return value;
}

}  // namespace graspldm_ros::core
