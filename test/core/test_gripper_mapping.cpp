// Panda ↔ WidowX mapping on the real URDFs: the TCP stays put, the fingers land on the same
// points, and the URDF base pose places the URDF's TCP link where the grasp's TCP is.
#include <random>

#include <gtest/gtest.h>

#include "graspldm_ros/core/gripper_mapping.h"

namespace gc = graspldm_ros::core;

namespace {

class GripperMappingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    panda_ = new gc::GripperModel(gc::GripperModel::load("panda", GRASPLDM_URDF_DIR));
    widowx_ = new gc::GripperModel(gc::GripperModel::load("widowx", GRASPLDM_URDF_DIR));
  }
  static void TearDownTestSuite() {
    delete panda_;
    delete widowx_;
  }
  static gc::GripperModel* panda_;
  static gc::GripperModel* widowx_;
};

gc::GripperModel* GripperMappingTest::panda_ = nullptr;
gc::GripperModel* GripperMappingTest::widowx_ = nullptr;

Eigen::Isometry3d randomPose(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng))
                      .normalized()
                      .toRotationMatrix();
  pose.translation() = 0.2 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  return pose;
}

}  // namespace

TEST_F(GripperMappingTest, PandaToWidowxKeepsTheTcpAndPads) {
  std::mt19937 rng(11);
  for (int i = 0; i < 50; ++i) {
    gc::Grasp grasp;
    grasp.pose = randomPose(rng);
    grasp.width = 0.05;
    const gc::Grasp mapped = gc::mapGraspToGripper(grasp, *panda_, *widowx_);
    EXPECT_TRUE(gc::tcpPose(mapped.pose, widowx_->tcpDepth())
                    .isApprox(gc::tcpPose(grasp.pose, panda_->tcpDepth()), 1e-12));
    // Pad centres coincide: same points between the fingers for both grippers.
    const auto panda_pads = panda_->fingerPadBoxes(grasp.width);
    const auto widowx_pads = widowx_->fingerPadBoxes(mapped.width);
    for (int side = 0; side < 2; ++side) {
      const Eigen::Vector3d p = grasp.pose * panda_pads[side].pose.translation();
      const Eigen::Vector3d w = mapped.pose * widowx_pads[side].pose.translation();
      // The pads differ in size, so compare along the closing axis only.
      const Eigen::Vector3d x = grasp.pose.linear().col(0);
      EXPECT_NEAR(p.dot(x), w.dot(x), 1e-9);
    }
    const gc::Grasp back = gc::mapGraspToGripper(mapped, *widowx_, *panda_);
    EXPECT_TRUE(back.pose.isApprox(grasp.pose, 1e-12));
  }
}

TEST_F(GripperMappingTest, WidthIsClampedToTheTargetRange) {
  gc::Grasp wide;
  wide.width = 0.08;
  EXPECT_DOUBLE_EQ(gc::mapGraspToGripper(wide, *panda_, *widowx_).width, widowx_->maxOpening());
  gc::Grasp narrow;
  narrow.width = 0.01;
  EXPECT_DOUBLE_EQ(gc::mapGraspToGripper(narrow, *panda_, *widowx_).width, widowx_->minOpening());
}

TEST_F(GripperMappingTest, UrdfBasePosePutsTheTcpLinkAtTheGraspTcp) {
  std::mt19937 rng(12);
  for (const gc::GripperModel* gripper : {panda_, widowx_}) {
    for (int i = 0; i < 20; ++i) {
      gc::Grasp grasp;
      grasp.pose = randomPose(rng);
      grasp.width = gripper->maxOpening();
      const Eigen::Isometry3d base = gc::urdfBasePose(grasp, *gripper);
      const Eigen::Isometry3d tcp_from_urdf =
          base * gripper->linkPoseInBase(gripper->tcpLink(), grasp.width);
      EXPECT_TRUE(tcp_from_urdf.translation().isApprox(
          gc::tcpPose(grasp.pose, gripper->tcpDepth()).translation(), 1e-9))
          << gripper->name();
      // Approach axis of the grasp = the gripper's approach in URDF terms.
      const Eigen::Vector3d approach_in_base =
          gripper->graspFrameInBase().linear() * gc::GripperModel::approachAxis();
      EXPECT_TRUE((base.linear() * approach_in_base).isApprox(grasp.pose.linear().col(2), 1e-9));
    }
  }
}
