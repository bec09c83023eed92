// GripperModel on the project's two URDFs (urdf/panda_hand.urdf, urdf/widowx_gripper.urdf) and on
// small hand-written URDFs for the error cases. No ROS needed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "graspldm_ros/core/gripper_model.h"

#ifndef GRASPLDM_URDF_DIR
#error "GRASPLDM_URDF_DIR must be defined (the repository's urdf/ folder)"
#endif

using graspldm_ros::core::CollisionBox;
using graspldm_ros::core::FingerJoint;
using graspldm_ros::core::GripperModel;
using graspldm_ros::core::GripperModelError;
using graspldm_ros::core::LinkInertial;

namespace {

const std::string kUrdfDir = GRASPLDM_URDF_DIR;
constexpr double kTol = 1e-9;

const GripperModel& panda() {
  static const GripperModel m = GripperModel::load("panda", kUrdfDir);
  return m;
}
const GripperModel& widowx() {
  static const GripperModel m = GripperModel::load("widowx", kUrdfDir);
  return m;
}

void expectVectorNear(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected, double tol,
                      const std::string& what = "") {
  EXPECT_NEAR(actual.x(), expected.x(), tol) << what;
  EXPECT_NEAR(actual.y(), expected.y(), tol) << what;
  EXPECT_NEAR(actual.z(), expected.z(), tol) << what;
}

/// Runs `f` and returns the GripperModelError message ("" and a test failure if none is thrown).
template <typename F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const GripperModelError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected GripperModelError, got another exception: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "expected GripperModelError, nothing thrown";
  return "";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

/// A minimal valid gripper; the pieces can be swapped to build broken variants.
struct TinyGripper {
  std::string robot = "tiny_gripper";
  std::string finger_joint_type = "prismatic";
  std::string right_mimic = R"(<mimic joint="j_left" multiplier="1"/>)";
  std::string grasp_link = "tiny_grasp_frame";
  std::string tcp_link = "tiny_tcp";
  std::string pad_geometry = R"(<box size="0.01 0.01 0.02"/>)";

  std::string xml() const {
    std::string limit = finger_joint_type == "prismatic"
                            ? R"(<limit lower="0" upper="0.05" effort="10" velocity="0.1"/>)"
                            : (finger_joint_type == "revolute"
                                   ? R"(<limit lower="0" upper="1" effort="10" velocity="0.1"/>)"
                                   : "");
    return R"(<?xml version="1.0"?>
<robot name=")" +
           robot + R"(">
  <link name="palm">
    <collision><geometry><box size="0.02 0.1 0.02"/></geometry></collision>
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <link name="left">
    <collision name="pad"><origin xyz="0 0.005 0.05"/><geometry>)" +
           pad_geometry + R"(</geometry></collision>
  </link>
  <link name="right">
    <collision name="pad"><origin xyz="0 -0.005 0.05"/><geometry>)" +
           pad_geometry + R"(</geometry></collision>
  </link>
  <link name=")" +
           grasp_link + R"("/>
  <link name=")" +
           tcp_link + R"("/>
  <joint name="j_left" type=")" +
           finger_joint_type + R"(">
    <parent link="palm"/><child link="left"/><axis xyz="0 1 0"/>)" +
           limit + R"(
  </joint>
  <joint name="j_right" type=")" +
           finger_joint_type + R"(">
    <parent link="palm"/><child link="right"/><axis xyz="0 -1 0"/>)" +
           limit + right_mimic + R"(
  </joint>
  <joint name="j_grasp" type="fixed">
    <parent link="palm"/><child link=")" +
           grasp_link + R"("/><origin rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="j_tcp" type="fixed">
    <parent link="palm"/><child link=")" +
           tcp_link + R"("/><origin xyz="0 0 0.05"/>
  </joint>
</robot>
)";
  }
};

/// Inertia of a solid box / cylinder (axis z) about its centre, in its own axes.
Eigen::Matrix3d shapeInertia(const CollisionBox& b, double mass) {
  const Eigen::Vector3d s = b.size;
  if (b.shape == CollisionBox::Shape::kCylinder) {
    const double r = 0.5 * s.x(), l = s.z();
    return Eigen::Vector3d(mass * (3 * r * r + l * l) / 12, mass * (3 * r * r + l * l) / 12,
                           mass * r * r / 2)
        .asDiagonal();
  }
  return Eigen::Vector3d(mass * (s.y() * s.y() + s.z() * s.z()) / 12,
                         mass * (s.x() * s.x() + s.z() * s.z()) / 12,
                         mass * (s.x() * s.x() + s.y() * s.y()) / 12)
      .asDiagonal();
}

double shapeVolume(const CollisionBox& b) {
  if (b.shape == CollisionBox::Shape::kCylinder)
    return M_PI * 0.25 * b.size.x() * b.size.x() * b.size.z();
  return b.size.prod();
}

}  // namespace

// ---- identity and loading --------------------------------------------------------------------

TEST(GripperModel, LoadsBothGrippersByName) {
  EXPECT_EQ(panda().name(), "panda");
  EXPECT_EQ(panda().robotName(), "panda_hand");
  EXPECT_EQ(panda().baseLink(), "panda_hand");
  EXPECT_EQ(panda().graspFrameLink(), "panda_grasp_frame");
  EXPECT_EQ(panda().tcpLink(), "panda_hand_tcp");
  EXPECT_EQ(widowx().name(), "widowx");
  EXPECT_EQ(widowx().baseLink(), "gripper_link");
  EXPECT_EQ(widowx().graspFrameLink(), "widowx_grasp_frame");
  EXPECT_EQ(widowx().tcpLink(), "ee_gripper_link");
  EXPECT_EQ(GripperModel::urdfFileName("PANDA"), "panda_hand.urdf");
  EXPECT_EQ(GripperModel::urdfFileName("widowx"), "widowx_gripper.urdf");
  EXPECT_EQ(GripperModel::urdfFileName("robotiq"), "");
  EXPECT_TRUE(contains(panda().sourcePath(), "panda_hand.urdf"));
  EXPECT_FALSE(panda().summary().empty());
}

TEST(GripperModel, LinkSetsMatchTheUrdfs) {
  const std::set<std::string> panda_links(panda().linkNames().begin(), panda().linkNames().end());
  EXPECT_EQ(panda_links,
            (std::set<std::string>{"panda_hand", "panda_leftfinger", "panda_rightfinger",
                                   "panda_hand_tcp", "panda_grasp_frame"}));
  const std::set<std::string> wx_links(widowx().linkNames().begin(), widowx().linkNames().end());
  EXPECT_EQ(wx_links,
            (std::set<std::string>{"gripper_link", "ee_arm_link", "fingers_link", "ee_gripper_link",
                                   "left_finger_link", "right_finger_link", "widowx_grasp_frame"}));
  EXPECT_EQ(panda().linkNames().front(), "panda_hand");
  EXPECT_TRUE(panda().hasLink("panda_leftfinger"));
  EXPECT_FALSE(panda().hasLink("panda_link8"));
}

TEST(GripperModel, LoadByPathAndFromStringAgree) {
  const std::string path = kUrdfDir + "/panda_hand.urdf";
  const GripperModel by_path = GripperModel::load(path, "");
  const GripperModel relative = GripperModel::load("panda_hand.urdf", kUrdfDir);
  const GripperModel from_string = GripperModel::fromUrdfString(panda().urdfXml());
  for (const GripperModel* m : {&by_path, &relative, &from_string}) {
    EXPECT_EQ(m->name(), "panda");
    EXPECT_DOUBLE_EQ(m->maxOpening(), panda().maxOpening());
    EXPECT_TRUE(m->graspFrameInBase().isApprox(panda().graspFrameInBase()));
  }
  EXPECT_TRUE(from_string.sourcePath().empty());
  EXPECT_TRUE(contains(panda().urdfXml(), "<robot name=\"panda_hand\">"));
}

// ---- fingers and opening ---------------------------------------------------------------------

TEST(GripperModel, PandaOpeningIsZeroToEightCentimetres) {
  const GripperModel& m = panda();
  EXPECT_NEAR(m.minOpening(), 0.0, kTol);
  EXPECT_NEAR(m.maxOpening(), 0.08, kTol);
  ASSERT_EQ(m.fingerJoints().size(), 2u);
  const FingerJoint& j1 = m.drivingJoint();
  EXPECT_EQ(j1.name, "panda_finger_joint1");
  EXPECT_EQ(j1.child_link, "panda_leftfinger");
  EXPECT_EQ(j1.parent_link, "panda_hand");
  EXPECT_TRUE(j1.driving);
  EXPECT_DOUBLE_EQ(j1.lower, 0.0);
  EXPECT_DOUBLE_EQ(j1.upper, 0.04);
  EXPECT_DOUBLE_EQ(j1.effort, 100.0);
  EXPECT_DOUBLE_EQ(j1.velocity, 0.2);
  const FingerJoint& j2 = m.fingerJoint("panda_finger_joint2");
  EXPECT_FALSE(j2.driving);
  EXPECT_EQ(j2.child_link, "panda_rightfinger");
  EXPECT_EQ(j2.mimic_joint, "panda_finger_joint1");
  EXPECT_DOUBLE_EQ(j2.multiplier, 1.0);
  EXPECT_DOUBLE_EQ(j2.offset, 0.0);
  EXPECT_NEAR(m.jointPositionForOpening(0.06), 0.03, kTol);
  EXPECT_NEAR(m.jointPositionForOpening(0.0), 0.0, kTol);
  EXPECT_NEAR(m.openingForJointPosition(0.04), 0.08, kTol);
  EXPECT_NEAR(m.openingForJointPosition(0.0125), 0.025, kTol);
  const auto q = m.jointPositions(0.05);
  ASSERT_EQ(q.size(), 2u);
  EXPECT_NEAR(q.at("panda_finger_joint1"), 0.025, kTol);
  EXPECT_NEAR(q.at("panda_finger_joint2"), 0.025, kTol);
}

TEST(GripperModel, WidowxTravelAndOpening) {
  const GripperModel& m = widowx();
  const FingerJoint& left = m.drivingJoint();
  EXPECT_EQ(left.name, "left_finger");
  EXPECT_EQ(left.child_link, "left_finger_link");
  EXPECT_DOUBLE_EQ(left.lower, 0.015);
  EXPECT_DOUBLE_EQ(left.upper, 0.037);
  EXPECT_GT(left.effort, 0.0);
  const FingerJoint& right = m.fingerJoint("right_finger");
  EXPECT_EQ(right.child_link, "right_finger_link");
  EXPECT_DOUBLE_EQ(right.lower, -0.037);
  EXPECT_DOUBLE_EQ(right.upper, -0.015);
  EXPECT_EQ(right.mimic_joint, "left_finger");
  EXPECT_DOUBLE_EQ(right.multiplier, -1.0);
  EXPECT_DOUBLE_EQ(right.positionFor(0.02), -0.02);
  EXPECT_NEAR(m.minDrivingPosition(), 0.015, kTol);
  EXPECT_NEAR(m.maxDrivingPosition(), 0.037, kTol);
  // The pads sit 9 mm inside the joint values (the real fingers' contact faces), so the opening
  // is 2 q - 0.018: 0.012 .. 0.056 m over the servo's 0.015 .. 0.037 m.
  EXPECT_NEAR(m.minOpening(), 0.012, kTol);
  EXPECT_NEAR(m.maxOpening(), 0.056, kTol);
  EXPECT_NEAR(m.jointPositionForOpening(0.05), 0.034, kTol);
  EXPECT_NEAR(m.openingForJointPosition(0.025), 0.032, kTol);
  const auto q = m.jointPositions(0.05);
  EXPECT_NEAR(q.at("left_finger"), 0.034, kTol);
  EXPECT_NEAR(q.at("right_finger"), -0.034, kTol);
}

// The WidowX's contact opening, where the Interbotix finger meshes touch (MuJoCo Menagerie's
// trossen_wx250s: contact points at (0.042, -0.009, +-0.012) m in the left finger link, mirrored
// in the right one, finger links 0.066 m along the approach), as the URDF the code reads gives
// it: 1.2 - 5.6 cm, the fingertips where they were (0.1075 - 0.108 m).
TEST(GripperModel, WidowxContactOpeningIsWhereTheRealFingersTouch) {
  const GripperModel& m = widowx();
  EXPECT_NEAR(m.minOpening(), 0.012, 0.0005);
  EXPECT_NEAR(m.maxOpening(), 0.056, 0.0005);
  for (double w : {m.minOpening(), 0.03, m.maxOpening()}) {
    const auto pads = m.fingerPadBoxes(w);
    const double inner[2] = {
        pads[0].pose.translation().x() - pads[0].halfExtentAlong(Eigen::Vector3d::UnitX()),
        pads[1].pose.translation().x() + pads[1].halfExtentAlong(Eigen::Vector3d::UnitX())};
    for (double z : {-0.012, 0.012}) {
      // Menagerie's contact points (finger-link frame: x approach, y closing) in the grasp frame
      // lie in the pads' inner faces, at the fingertips (within 0.5 mm).
      const Eigen::Vector3d p[2] = {
          m.linkPose("left_finger_link", w) * Eigen::Vector3d(0.042, -0.009, z),
          m.linkPose("right_finger_link", w) * Eigen::Vector3d(0.042, 0.009, z)};
      for (int side = 0; side < 2; ++side) {
        EXPECT_NEAR(p[side].x(), inner[side], 1e-9) << side << " " << w;
        const double tip = pads[side].pose.translation().z() +
                           pads[side].halfExtentAlong(Eigen::Vector3d::UnitZ());
        EXPECT_NEAR(p[side].z(), tip, 0.0005 + 1e-9) << side << " " << w;
        EXPECT_GE(tip, 0.1075 - 1e-9);
        EXPECT_LE(tip, 0.108 + 1e-9);
      }
    }
  }
}

TEST(GripperModel, FingerAxesAreAlongTheClosingAxis) {
  EXPECT_TRUE(
      panda().fingerJoint("panda_finger_joint1").axis.isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_TRUE(
      panda().fingerJoint("panda_finger_joint2").axis.isApprox(-Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_EQ(panda().fingerJoint("panda_finger_joint1").side, +1);
  EXPECT_EQ(panda().fingerJoint("panda_finger_joint2").side, -1);
  // WidowX: both joints have axis +y of fingers_link; the right one moves by -q.
  EXPECT_TRUE(widowx().fingerJoint("left_finger").axis.isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_TRUE(widowx().fingerJoint("right_finger").axis.isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_EQ(widowx().fingerJoint("left_finger").side, +1);
  EXPECT_EQ(widowx().fingerJoint("right_finger").side, -1);
  EXPECT_EQ(GripperModel::closingAxis(), Eigen::Vector3d::UnitX());
  EXPECT_EQ(GripperModel::approachAxis(), Eigen::Vector3d::UnitZ());
}

// ---- frames ----------------------------------------------------------------------------------

TEST(GripperModel, TcpOffsets) {
  expectVectorNear(panda().tcpOffset().translation(), Eigen::Vector3d(0, 0, 0.1034), 1e-12);
  expectVectorNear(widowx().tcpOffset().translation(), Eigen::Vector3d(0, 0, 0.093575), 1e-12);
  EXPECT_NEAR(panda().tcpDepth(), 0.1034, 1e-12);
  EXPECT_NEAR(widowx().tcpDepth(), 0.093575, 1e-12);
  // In the URDF base frames: Panda along z of panda_hand, WidowX along x of gripper_link.
  expectVectorNear(panda().linkPoseInBase("panda_hand_tcp", 0.04).translation(),
                   Eigen::Vector3d(0, 0, 0.1034), 1e-12);
  expectVectorNear(widowx().linkPoseInBase("ee_gripper_link", 0.04).translation(),
                   Eigen::Vector3d(0.093575, 0, 0), 1e-12);
  expectVectorNear(widowx().linkPoseInBase("ee_arm_link", 0.04).translation(),
                   Eigen::Vector3d(0.043, 0, 0), 1e-12);
  expectVectorNear(widowx().linkPoseInBase("fingers_link", 0.04).translation(),
                   Eigen::Vector3d(0.066, 0, 0), 1e-12);
}

TEST(GripperModel, PandaGraspFrameClosesAlongHandY) {
  const Eigen::Isometry3d g = panda().graspFrameInBase();
  expectVectorNear(g.translation(), Eigen::Vector3d::Zero(), 1e-15);
  // Columns = grasp frame axes in panda_hand: x = hand y (closing), z = hand z (approach).
  expectVectorNear(g.linear().col(0), Eigen::Vector3d::UnitY(), 1e-12, "closing axis");
  expectVectorNear(g.linear().col(1), -Eigen::Vector3d::UnitX(), 1e-12);
  expectVectorNear(g.linear().col(2), Eigen::Vector3d::UnitZ(), 1e-12, "approach axis");
  EXPECT_TRUE(
      panda().linkPose("panda_grasp_frame", 0.03).isApprox(Eigen::Isometry3d::Identity(), 1e-12));
}

TEST(GripperModel, WidowxGraspFrameRpyGivesColumnsEyEzEx) {
  Eigen::Matrix3d expected;
  expected.col(0) = Eigen::Vector3d::UnitY();  // closing = gripper_link y
  expected.col(1) = Eigen::Vector3d::UnitZ();
  expected.col(2) = Eigen::Vector3d::UnitX();  // approach = gripper_link x
  const Eigen::Isometry3d g = widowx().graspFrameInBase();
  EXPECT_LT((g.linear() - expected).cwiseAbs().maxCoeff(), 1e-12) << g.linear();
  expectVectorNear(g.translation(), Eigen::Vector3d::Zero(), 1e-15);
  // rpy (pi/2, 0, pi/2) in URDF's convention R = Rz(yaw) Ry(pitch) Rx(roll).
  const Eigen::Matrix3d rpy = (Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(0.0, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
  EXPECT_LT((rpy - expected).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(expected.determinant(), 1.0, 1e-15);
}

TEST(GripperModel, FingerLinksFollowTheOpening) {
  for (double w : {0.0, 0.02, 0.05, 0.08}) {
    expectVectorNear(panda().linkPoseInBase("panda_leftfinger", w).translation(),
                     Eigen::Vector3d(0, w / 2, 0.0584), 1e-12);
    expectVectorNear(panda().linkPoseInBase("panda_rightfinger", w).translation(),
                     Eigen::Vector3d(0, -w / 2, 0.0584), 1e-12);
    expectVectorNear(panda().linkPose("panda_leftfinger", w).translation(),
                     Eigen::Vector3d(w / 2, 0, 0.0584), 1e-12);
    expectVectorNear(panda().linkPose("panda_rightfinger", w).translation(),
                     Eigen::Vector3d(-w / 2, 0, 0.0584), 1e-12);
  }
  // WidowX: the finger links sit at the joint value q = w / 2 + 0.009 (pads 9 mm inside it).
  for (double w : {0.012, 0.03, 0.056}) {
    const double q = w / 2 + 0.009;
    expectVectorNear(widowx().linkPoseInBase("left_finger_link", w).translation(),
                     Eigen::Vector3d(0.066, q, 0), 1e-12);
    expectVectorNear(widowx().linkPoseInBase("right_finger_link", w).translation(),
                     Eigen::Vector3d(0.066, -q, 0), 1e-12);
    expectVectorNear(widowx().linkPose("left_finger_link", w).translation(),
                     Eigen::Vector3d(q, 0, 0.066), 1e-12);
  }
}

// ---- geometry --------------------------------------------------------------------------------

TEST(GripperModel, FingerPadsAreSeparatedByTheOpening) {
  for (const GripperModel* m : {&panda(), &widowx()}) {
    for (int k = 0; k <= 10; ++k) {
      const double w = m->minOpening() + (m->maxOpening() - m->minOpening()) * k / 10.0;
      const auto pads = m->fingerPadBoxes(w);
      const Eigen::Vector3d x = GripperModel::closingAxis();
      const double left_inner = pads[0].pose.translation().x() - pads[0].halfExtentAlong(x);
      const double right_inner = pads[1].pose.translation().x() + pads[1].halfExtentAlong(x);
      EXPECT_NEAR(left_inner - right_inner, w, 1e-12) << m->name() << " w=" << w;
      EXPECT_NEAR(left_inner, w / 2, 1e-12) << m->name();  // symmetric about the approach axis
      EXPECT_GT(pads[0].pose.translation().x(), 0.0);
      EXPECT_LT(pads[1].pose.translation().x(), 0.0);
      // Pad centres at the TCP depth (within 3 mm) and on the closing axis.
      for (const auto& p : pads) {
        EXPECT_NEAR(p.pose.translation().z(), m->tcpDepth(), 0.003) << m->name() << " " << p.link;
        EXPECT_NEAR(p.pose.translation().y(), 0.0, 1e-12);
        EXPECT_EQ(p.name, "pad");
      }
    }
  }
  const auto pads = panda().fingerPadBoxes(0.08);
  EXPECT_EQ(pads[0].link, "panda_leftfinger");
  EXPECT_EQ(pads[1].link, "panda_rightfinger");
  EXPECT_NEAR(pads[0].pose.translation().z(), 0.0584 + 0.04525, 1e-12);  // 0.10365
  // 17.5 x 15.2 x 18.5 mm: 15.2 across the closing axis, 18.5 along the approach.
  EXPECT_NEAR(pads[0].halfExtentAlong(Eigen::Vector3d::UnitX()), 0.0152 / 2, 1e-12);
  EXPECT_NEAR(pads[0].halfExtentAlong(Eigen::Vector3d::UnitY()), 0.0175 / 2, 1e-12);
  EXPECT_NEAR(pads[0].halfExtentAlong(Eigen::Vector3d::UnitZ()), 0.0185 / 2, 1e-12);
  EXPECT_EQ(panda().padLinks()[0], "panda_leftfinger");
  EXPECT_EQ(widowx().padLinks()[1], "right_finger_link");
}

TEST(GripperModel, PandaCollisionBoxesHavePublishedDimensions) {
  const auto boxes = panda().collisionBoxes(0.08);
  ASSERT_EQ(boxes.size(), 6u);  // mount + palm, body + pad per finger
  double palm_top = 0.0, fingertip = 0.0;
  bool saw_cylinder = false;
  for (const auto& b : boxes) {
    const double top = b.pose.translation().z() + b.halfExtentAlong(Eigen::Vector3d::UnitZ());
    if (b.link == "panda_hand") palm_top = std::max(palm_top, top);
    if (b.link != "panda_hand") fingertip = std::max(fingertip, top);
    if (b.shape == CollisionBox::Shape::kCylinder) {
      saw_cylinder = true;  // mount cylinder r 31 mm, 16 mm long → 62 x 62 x 16 mm bounding box
      expectVectorNear(b.size, Eigen::Vector3d(0.062, 0.062, 0.016), 1e-12);
      EXPECT_EQ(b.name, "mount");
    }
    EXPECT_TRUE((b.size.array() > 0.0).all());
  }
  EXPECT_TRUE(saw_cylinder);
  EXPECT_NEAR(palm_top, 0.066, 1e-12);
  EXPECT_NEAR(fingertip, 0.112, 0.0015);
  // The corners of a box lie at the half extents.
  const auto corners = boxes.front().corners();
  double zmax = -1.0;
  for (const auto& c : corners) zmax = std::max(zmax, c.z());
  EXPECT_NEAR(zmax,
              boxes.front().pose.translation().z() +
                  boxes.front().halfExtentAlong(Eigen::Vector3d::UnitZ()),
              1e-12);
}

TEST(GripperModel, WidowxCollisionBoxesInGraspFrame) {
  const auto boxes = widowx().collisionBoxes(0.056);
  ASSERT_EQ(boxes.size(), 6u);  // servo, bar, body + pad per finger
  for (const auto& b : boxes) {
    // Everything lies in front of the base (approach +z) and within the fingertips.
    EXPECT_GE(b.pose.translation().z() - b.halfExtentAlong(Eigen::Vector3d::UnitZ()), -1e-12)
        << b.link;
    EXPECT_LE(b.pose.translation().z() + b.halfExtentAlong(Eigen::Vector3d::UnitZ()), 0.11)
        << b.link;
  }
}

TEST(GripperModel, PalmClearanceIsTheHandsDepthAboveTheTcp) {
  // WidowX: the bar between the fingers ends at z = 0.066, 27.6 mm short of the TCP (0.0936).
  EXPECT_NEAR(widowx().palmClearance(), 0.093575 - 0.066, 1e-6);
  // Panda: its hand body ends at z = 0.066 (0.041 + 0.025), 37.4 mm short of the TCP.
  EXPECT_NEAR(panda().palmClearance(), 0.1034 - 0.066, 1e-6);
}

TEST(GripperModel, ContactGraspNetControlPointsLieOnThePandaFingers) {
  // The Panda's control points (docs/simulation.md): (±0.05269, ∓0.00006, 0.07527) and (±0.05269,
  // ∓0.00006, 0.10527), fully open.
  const auto boxes = panda().collisionBoxes(0.08);
  auto inside_some = [&](const Eigen::Vector3d& p, const std::string& link) {
    for (const auto& b : boxes) {
      if (b.link != link) continue;
      const Eigen::Vector3d local = b.pose.inverse() * p;
      if ((local.cwiseAbs().array() <= 0.5 * b.size.array() + 1e-9).all()) return true;
    }
    return false;
  };
  EXPECT_TRUE(inside_some({0.05269, -0.00006, 0.10527}, "panda_leftfinger"));
  EXPECT_TRUE(inside_some({0.05269, -0.00006, 0.07527}, "panda_leftfinger"));
  EXPECT_TRUE(inside_some({-0.05269, 0.00006, 0.10527}, "panda_rightfinger"));
  EXPECT_TRUE(inside_some({-0.05269, 0.00006, 0.07527}, "panda_rightfinger"));
}

// ---- mass properties -------------------------------------------------------------------------

TEST(GripperModel, EveryLinkHasMassAndPositiveDefiniteInertia) {
  for (const GripperModel* m : {&panda(), &widowx()}) {
    EXPECT_EQ(m->inertials().size(), m->linkNames().size());
    for (const LinkInertial& in : m->inertials()) {
      EXPECT_TRUE(in.present) << m->name() << " " << in.link;
      EXPECT_GT(in.mass, 0.0) << m->name() << " " << in.link;
      EXPECT_TRUE(in.inertia.isApprox(in.inertia.transpose())) << in.link;
      const Eigen::Vector3d ev =
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(in.inertia).eigenvalues();
      EXPECT_GT(ev.minCoeff(), 0.0) << m->name() << " " << in.link;
      // Principal moments of a real body satisfy the triangle inequality.
      EXPECT_LE(ev(2), ev(0) + ev(1) + 1e-15) << m->name() << " " << in.link;
    }
  }
  EXPECT_NEAR(panda().inertial("panda_hand").mass, 0.73, 1e-12);
  EXPECT_NEAR(panda().inertial("panda_leftfinger").mass, 0.015, 1e-12);
  EXPECT_NEAR(panda().totalMass(), 0.73 + 2 * 0.015 + 2 * 0.001, 1e-12);
}

TEST(GripperModel, InertialsMatchTheCollisionShapesAtUniformDensity) {
  for (const GripperModel* m : {&panda(), &widowx()}) {
    const double w = m->minOpening();
    const auto boxes = m->collisionBoxes(w);
    for (const LinkInertial& in : m->inertials()) {
      std::vector<CollisionBox> mine;
      for (const auto& b : boxes) {
        if (b.link == in.link) mine.push_back(b);
      }
      if (mine.empty()) {
        // Pure frame: nominal 1 g with the inertia of a 10 mm cube.
        EXPECT_NEAR(in.mass, 0.001, 1e-12) << in.link;
        EXPECT_LT(
            (in.inertia - Eigen::Matrix3d::Identity() * 0.001 * 2e-4 / 12).cwiseAbs().maxCoeff(),
            1e-13)
            << in.link;
        continue;
      }
      // Shapes in the link frame.
      const Eigen::Isometry3d link_inv = m->linkPose(in.link, w).inverse();
      double volume = 0.0;
      for (const auto& b : mine) volume += shapeVolume(b);
      Eigen::Vector3d com = Eigen::Vector3d::Zero();
      for (const auto& b : mine)
        com += in.mass * shapeVolume(b) / volume * (link_inv * b.pose).translation();
      com /= in.mass;
      Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
      for (const auto& b : mine) {
        const double mi = in.mass * shapeVolume(b) / volume;
        const Eigen::Isometry3d local = link_inv * b.pose;
        const Eigen::Vector3d d = local.translation() - com;
        inertia += local.linear() * shapeInertia(b, mi) * local.linear().transpose() +
                   mi * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
      }
      const Eigen::Matrix3d r = in.origin.linear();
      const Eigen::Matrix3d in_origin_axes = r.transpose() * inertia * r;
      expectVectorNear(in.origin.translation(), com, 1e-6, m->name() + " " + in.link + " COM");
      const double scale = inertia.cwiseAbs().maxCoeff();
      EXPECT_LT((in.inertia - in_origin_axes).cwiseAbs().maxCoeff(), 1e-5 * scale)
          << m->name() << " " << in.link << "\nURDF:\n"
          << in.inertia << "\nshapes:\n"
          << in_origin_axes;
    }
  }
}

// ---- checked openings ------------------------------------------------------------------------

TEST(GripperModel, OpeningsOutOfRangeThrow) {
  const std::string msg = errorOf([] { panda().jointPositionForOpening(0.09); });
  EXPECT_TRUE(contains(msg, "outside")) << msg;
  EXPECT_TRUE(contains(msg, "panda")) << msg;
  errorOf([] { panda().jointPositionForOpening(-0.001); });
  errorOf([] { panda().jointPositionForOpening(std::nan("")); });
  errorOf([] { panda().collisionBoxes(0.081); });
  errorOf([] { panda().fingerPadBoxes(-0.01); });
  errorOf([] { panda().linkPose("panda_leftfinger", 0.1); });
  errorOf([] { panda().jointPositions(0.5); });
  errorOf([] { widowx().jointPositionForOpening(0.01); });  // below 0.012
  errorOf([] { widowx().openingForJointPosition(0.01); });  // below 0.015
  const std::string link_msg = errorOf([] { panda().linkPose("panda_link8", 0.04); });
  EXPECT_TRUE(contains(link_msg, "panda_link8")) << link_msg;
  errorOf([] { panda().fingerJoint("panda_joint7"); });
  errorOf([] { panda().clampOpening(std::nan("")); });
  // Within the tolerance: accepted and clamped.
  EXPECT_NEAR(panda().jointPositionForOpening(0.08 + 1e-12), 0.04, 1e-15);
  EXPECT_TRUE(panda().isValidOpening(0.0));
  EXPECT_FALSE(panda().isValidOpening(0.0801));
  EXPECT_FALSE(widowx().isValidOpening(0.011));
  EXPECT_FALSE(widowx().isValidOpening(0.057));
  EXPECT_DOUBLE_EQ(panda().clampOpening(0.1), 0.08);
  EXPECT_DOUBLE_EQ(panda().clampOpening(-0.1), 0.0);
  EXPECT_NEAR(widowx().clampOpening(0.0), 0.012, 1e-12);
}

// ---- error cases -----------------------------------------------------------------------------

TEST(GripperModel, MissingFileGivesAClearMessage) {
  const std::string path = kUrdfDir + "/no_such_gripper.urdf";
  const std::string msg = errorOf([&] { GripperModel::fromUrdfFile(path); });
  EXPECT_TRUE(contains(msg, "does not exist")) << msg;
  EXPECT_TRUE(contains(msg, path)) << msg;
  const std::string dir_msg = errorOf([] { GripperModel::fromUrdfFile(kUrdfDir); });
  EXPECT_TRUE(contains(dir_msg, "not a regular file")) << dir_msg;
  const std::string unknown = errorOf([] { GripperModel::load("robotiq", kUrdfDir); });
  EXPECT_TRUE(contains(unknown, "unknown gripper 'robotiq'")) << unknown;
  EXPECT_TRUE(contains(unknown, "panda")) << unknown;
  const std::string no_dir = errorOf([] { GripperModel::load("panda", ""); });
  EXPECT_TRUE(contains(no_dir, "urdf_dir")) << no_dir;
}

TEST(GripperModel, BrokenXmlGivesAClearMessage) {
  const std::string broken =
      "<?xml version=\"1.0\"?>\n<robot name=\"x\">\n  <link name=\"a\">\n</robot>\n";
  const std::string msg = errorOf([&] { GripperModel::fromUrdfString(broken); });
  EXPECT_TRUE(contains(msg, "invalid URDF")) << msg;
  const std::string empty = errorOf([] { GripperModel::fromUrdfString("  \n"); });
  EXPECT_TRUE(contains(empty, "empty URDF")) << empty;
  const std::string not_urdf =
      errorOf([] { GripperModel::fromUrdfString("<html><body/></html>"); });
  EXPECT_TRUE(contains(not_urdf, "invalid URDF")) << not_urdf;
  // The file name appears when the broken XML comes from a file.
  const std::string path = ::testing::TempDir() + "/graspldm_broken.urdf";
  {
    std::ofstream out(path);
    out << broken;
  }
  const std::string file_msg = errorOf([&] { GripperModel::fromUrdfFile(path); });
  EXPECT_TRUE(contains(file_msg, path)) << file_msg;
  std::remove(path.c_str());
}

TEST(GripperModel, UrdfWithoutPrismaticJointsIsRejected) {
  TinyGripper g;
  ASSERT_NO_THROW(GripperModel::fromUrdfString(g.xml()));
  g.finger_joint_type = "revolute";
  const std::string msg = errorOf([&] { GripperModel::fromUrdfString(g.xml()); });
  EXPECT_TRUE(contains(msg, "no prismatic joints")) << msg;
  EXPECT_TRUE(contains(msg, "tiny_gripper")) << msg;
}

TEST(GripperModel, TinyGripperIsDetectedWithoutASpec) {
  const GripperModel m = GripperModel::fromUrdfString(TinyGripper().xml());
  EXPECT_EQ(m.name(), "tiny");  // from the grasp frame's prefix
  EXPECT_EQ(m.baseLink(), "palm");
  EXPECT_EQ(m.tcpLink(), "tiny_tcp");
  EXPECT_NEAR(m.minOpening(), 0.0, kTol);
  EXPECT_NEAR(m.maxOpening(), 0.1, kTol);
  EXPECT_NEAR(m.tcpDepth(), 0.05, 1e-12);
}

TEST(GripperModel, MissingFramesAndBadFingersAreRejected) {
  {
    TinyGripper g;
    g.grasp_link = "tool_frame";
    const std::string msg = errorOf([&] { GripperModel::fromUrdfString(g.xml()); });
    EXPECT_TRUE(contains(msg, "grasp frame")) << msg;
    GripperModel::Spec spec;
    spec.grasp_frame_link = "tool_frame";
    spec.name = "custom";
    const GripperModel m = GripperModel::fromUrdfString(g.xml(), spec);
    EXPECT_EQ(m.name(), "custom");
    EXPECT_EQ(m.graspFrameLink(), "tool_frame");
  }
  {
    TinyGripper g;
    g.tcp_link = "tip";
    const std::string msg = errorOf([&] { GripperModel::fromUrdfString(g.xml()); });
    EXPECT_TRUE(contains(msg, "TCP")) << msg;
    GripperModel::Spec spec;
    spec.tcp_link = "tip";
    EXPECT_EQ(GripperModel::fromUrdfString(g.xml(), spec).tcpLink(), "tip");
    spec.tcp_link = "nowhere";
    const std::string bad = errorOf([&] { GripperModel::fromUrdfString(g.xml(), spec); });
    EXPECT_TRUE(contains(bad, "nowhere")) << bad;
  }
  {
    TinyGripper g;
    g.right_mimic = "";
    const std::string msg = errorOf([&] { GripperModel::fromUrdfString(g.xml()); });
    EXPECT_TRUE(contains(msg, "exactly one non-mimic")) << msg;
  }
  {
    TinyGripper g;
    g.pad_geometry = R"(<mesh filename="package://x/pad.stl"/>)";
    const std::string msg = errorOf([&] { GripperModel::fromUrdfString(g.xml()); });
    EXPECT_TRUE(contains(msg, "mesh")) << msg;
  }
}
