// The run-time lookup of the package's share directory: the environment override, rospack
// (the sourced devel space while the tests run), and the error that says what to source.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "graspldm_ros/core/package_paths.h"

namespace {

namespace fs = std::filesystem;
namespace paths = graspldm_ros::paths;

/// Sets (or unsets, for nullopt) an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::optional<std::string>& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value)
      ::setenv(name, value->c_str(), 1);
    else
      ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_)
      ::setenv(name_, old_->c_str(), 1);
    else
      ::unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(PackagePaths, EnvironmentOverrideWinsAndLosesItsTrailingSlash) {
  const fs::path dir = fs::temp_directory_path() / "graspldm_package_paths_test";
  fs::create_directories(dir);
  ScopedEnv env("GRASPLDM_PACKAGE_DIR", dir.string() + "/");
  EXPECT_EQ(paths::packageDir(), dir.string());
  EXPECT_EQ(paths::packagePath("urdf"), dir.string() + "/urdf");
  fs::remove_all(dir);
}

TEST(PackagePaths, OverrideThatIsNoDirectoryIsAnError) {
  ScopedEnv env("GRASPLDM_PACKAGE_DIR", std::string("/nonexistent/graspldm_ros"));
  try {
    paths::packageDir();
    FAIL() << "no error for a missing directory";
  } catch (const paths::PackagePathError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/graspldm_ros"), std::string::npos)
        << e.what();
  }
}

TEST(PackagePaths, RospackFindsTheSourcedPackageWithItsFiles) {
  ScopedEnv env("GRASPLDM_PACKAGE_DIR", std::nullopt);
  const std::string dir = paths::packageDir();
  EXPECT_TRUE(fs::is_directory(dir + "/urdf")) << dir;
  EXPECT_TRUE(fs::is_regular_file(dir + "/config/tools/trial_protocol.yaml")) << dir;
  EXPECT_TRUE(fs::is_regular_file(dir + "/package.xml")) << dir;
}

TEST(PackagePaths, WithoutEitherTheErrorSaysWhatToSource) {
  ScopedEnv env("GRASPLDM_PACKAGE_DIR", std::nullopt);
  ScopedEnv rpp("ROS_PACKAGE_PATH", std::string("/nonexistent"));
  try {
    const std::string dir = paths::packageDir();
    FAIL() << "found " << dir << " without a package path";
  } catch (const paths::PackagePathError& e) {
    EXPECT_NE(std::string(e.what()).find("setup.bash"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("GRASPLDM_PACKAGE_DIR"), std::string::npos) << e.what();
  }
}

}  // namespace
