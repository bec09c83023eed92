// Where the package's files (urdf/, config/, models/) are at run time, in the source tree, the
// devel space or an install prefix alike; nothing compiled in points at the source tree.
//
//   const std::string urdf_dir = graspldm_ros::paths::packagePath("urdf");
//
// The share directory is $GRASPLDM_PACKAGE_DIR when set (a tree that is not on
// ROS_PACKAGE_PATH), else rospack's path of graspldm_ros, which the sourced setup.bash of
// the devel or the install space provides. The header is ROS-free; its library
// (graspldm_package_paths, apart from graspldm_core, which stays ROS-free) links roslib.
#pragma once

#include <stdexcept>
#include <string>

namespace graspldm_ros::paths {

/// Neither $GRASPLDM_PACKAGE_DIR nor rospack gives a usable share directory; the message says
/// what to source or set.
class PackagePathError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The package's share directory (no trailing '/'). Throws PackagePathError.
std::string packageDir();

/// packageDir() + "/" + relative, e.g. "config/tools/declutter.yaml". Throws PackagePathError.
std::string packagePath(const std::string& relative);

}  // namespace graspldm_ros::paths
