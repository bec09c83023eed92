// Message conversions need no ROS master: plain gtest on random grasps.
#include <random>

#include <gtest/gtest.h>

#include "graspldm_ros/ros/grasp_msg_conversions.h"

namespace gc = graspldm_ros::core;
namespace conv = graspldm_ros::conversions;

namespace {

gc::Grasp randomGrasp(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  gc::Grasp g;
  g.pose.linear() = Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng))
                        .normalized()
                        .toRotationMatrix();
  g.pose.translation() = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  g.width = 0.04;
  g.confidence = 0.25;
  g.qualities = {{"epsilon", 0.125}, {"force_closure", 1.0}};
  return g;
}

}  // namespace

TEST(GraspMsgConversions, PoseRoundTrip) {
  std::mt19937 rng(7);
  for (int i = 0; i < 500; ++i) {
    const gc::Grasp g = randomGrasp(rng);
    const Eigen::Isometry3d back = conv::fromPoseMsg(conv::toPoseMsg(g.pose));
    EXPECT_TRUE(back.isApprox(g.pose, 1e-12));
  }
}

TEST(GraspMsgConversions, GraspArrayRoundTripKeepsNamedQualities) {
  std::mt19937 rng(8);
  std::vector<gc::Grasp> grasps;
  for (int i = 0; i < 20; ++i) grasps.push_back(randomGrasp(rng));
  grasps[3].qualities.erase("epsilon");
  std_msgs::Header header;
  header.frame_id = "world";
  const std::vector<std::string> names = {"epsilon", "force_closure", "volume"};
  const auto msg = conv::toMsg(grasps, names, "panda", header);
  EXPECT_EQ(msg.header.frame_id, "world");
  EXPECT_EQ(msg.gripper, "panda");
  ASSERT_EQ(msg.grasps.size(), 20u);
  ASSERT_EQ(msg.grasps[0].qualities.size(), 3u);
  EXPECT_TRUE(std::isnan(msg.grasps[0].qualities[2]));  // "volume" was never set
  const auto back = conv::fromMsg(msg);
  ASSERT_EQ(back.size(), grasps.size());
  for (size_t i = 0; i < grasps.size(); ++i) {
    EXPECT_TRUE(back[i].pose.isApprox(grasps[i].pose, 1e-12));
    EXPECT_FLOAT_EQ(back[i].width, 0.04f);
    EXPECT_FLOAT_EQ(back[i].confidence, 0.25f);
    EXPECT_EQ(back[i].qualities, grasps[i].qualities);  // NaN entries are dropped again
  }
}

TEST(GraspMsgConversions, StampedHelpers) {
  graspldm_ros::Grasp g;
  g.pose.orientation.w = 1.0;
  g.pose.position.x = 0.5;
  std_msgs::Header header;
  header.frame_id = "world";
  const auto base = conv::toPoseStamped(g, header);
  EXPECT_EQ(base.header.frame_id, "world");
  EXPECT_DOUBLE_EQ(base.pose.position.x, 0.5);
  const auto tcp = conv::toTcpPoseStamped(g, header, 0.1034);
  EXPECT_NEAR(tcp.pose.position.z, 0.1034, 1e-12);
  const auto pre = conv::toPreGraspPoseStamped(g, header, 0.05);
  EXPECT_NEAR(pre.pose.position.z, -0.05, 1e-12);
}

TEST(GraspMsgConversions, BadMessagesAreRejected) {
  graspldm_ros::Grasp zero_quaternion;
  EXPECT_THROW(conv::fromMsg(zero_quaternion, {}), gc::GraspError);
  graspldm_ros::Grasp nan;
  nan.pose.orientation.w = 1.0;
  nan.pose.position.y = std::nanf("");
  EXPECT_THROW(conv::fromMsg(nan, {}), gc::GraspError);
  graspldm_ros::Grasp mismatched;
  mismatched.pose.orientation.w = 1.0;
  mismatched.qualities = {1.0f, 2.0f};
  EXPECT_THROW(conv::fromMsg(mismatched, {"epsilon"}), gc::GraspError);
}
