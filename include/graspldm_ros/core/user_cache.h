// Where the package keeps caches that outlive a run (convex decompositions of object meshes,
// for instance): recomputing them costs minutes for scanned meshes, and they are safe to delete.
// ROS-free.
#pragma once

#include <string>

namespace graspldm_ros::core {

/// $GRASPLDM_CACHE_DIR, else $XDG_CACHE_HOME/graspldm_ros, else $HOME/.cache/graspldm_ros, with
/// "/" + sub appended when sub is not empty. Empty when none of the three variables is set.
/// Nothing is created here; the caches create their folder when they first write.
std::string userCacheDir(const std::string& sub = "");

/// "auto" → userCacheDir(sub); "" or "none" → "" (no cache); anything else unchanged.
std::string resolveCacheDir(const std::string& value, const std::string& sub);

}  // namespace graspldm_ros::core
