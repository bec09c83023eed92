#include "graspldm_ros/core/package_paths.h"

#include <cstdlib>
#include <filesystem>

#include <ros/package.h>

namespace graspldm_ros::paths {

std::string packageDir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("GRASPLDM_PACKAGE_DIR"); env != nullptr && *env != '\0') {
    std::error_code ec;
    if (!fs::is_directory(env, ec))
      throw PackagePathError(std::string("GRASPLDM_PACKAGE_DIR='") + env +
                             "' is not a directory (unset it to use rospack's graspldm_ros)");
    std::string dir = env;
    while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
    return dir;
  }
  // getPath returns "" (after rospack's own message) when ROS_PACKAGE_PATH does not hold it.
  const std::string dir = ros::package::getPath("graspldm_ros");
  if (dir.empty())
    throw PackagePathError(
        "cannot find the graspldm_ros package files: source the setup.bash of its devel or "
        "install space (ROS_PACKAGE_PATH must contain it), or set GRASPLDM_PACKAGE_DIR to its "
        "share directory");
  return dir;
}

std::string packagePath(const std::string& relative) { return packageDir() + "/" + relative; }

}  // namespace graspldm_ros::paths
