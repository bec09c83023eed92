// The cluster scripts on a real Slurm: scripts/slurm/test_local_cluster.sh starts a single-node
// cluster (munge, slurmctld, slurmd) on this machine, labels the tiny dataset as a 3-task array
// job plus a dependent merge job, and compares the result with a one-process run.
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "../support/temp_dir.h"

namespace {

bool onPath(const std::string& tool) {
  return std::system(("command -v " + tool + " > /dev/null 2>&1").c_str()) == 0;
}

TEST(SlurmCluster, ArrayJobAndMergeGiveTheDataOfOneRun) {
  if (!onPath("slurmctld") || !onPath("munged")) {
    GTEST_SKIP() << "slurm-wlm / munge not installed (scripts/install_deps.sh installs them)";
  }
  graspldm_ros::test_support::TempDir dir("graspldm_slurm");
  const std::string log = dir.file("run.log");
  const std::string cmd = std::string("bash ") + GRASPLDM_REPO_DIR +
                          "/scripts/slurm/test_local_cluster.sh " + dir.path().string() + " > " +
                          log + " 2>&1";
  const int status = std::system(cmd.c_str());
  const int exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (std::system(("tail -n 30 " + log).c_str()) != 0) ADD_FAILURE() << "no log at " << log;
  EXPECT_EQ(exit_code, 0) << "see the log above";
  EXPECT_EQ(std::system(("grep -q '^same data:' " + log).c_str()), 0);
}

}  // namespace
