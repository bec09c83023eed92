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
    // The inner pad faces coincide along the closing axis: the fingers touch the same points.
    // (The pads differ in thickness, so their centres do not.)
    const auto panda_pads = panda_->fingerPadBoxes(grasp.width);
    const auto widowx_pads = widowx_->fingerPadBoxes(mapped.width);
    const Eigen::Vector3d x = grasp.pose.linear().col(0);
    for (int side = 0; side < 2; ++side) {
      const double inward = side == 0 ? -1.0 : 1.0;  // pad [0] is on the +x side
      auto innerFace = [&](const gc::CollisionBox& pad, const Eigen::Isometry3d& base) {
        const double half = pad.halfExtentAlong(Eigen::Vector3d::UnitX());
        return (base * pad.pose.translation()).dot(x) + inward * half;
      };
      EXPECT_NEAR(innerFace(panda_pads[side], grasp.pose),
                  innerFace(widowx_pads[side], mapped.pose), 1e-9);
      EXPECT_NEAR(innerFace(panda_pads[side], grasp.pose) - grasp.pose.translation().dot(x),
                  -inward * grasp.width / 2, 1e-9);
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
