// The model-free steps of grasp generation: cloud checks, round seeds and merging, ranking,
// thresholding, the FCL scene filter (Panda hand against a hand-made box cloud and the table),
// and the marker / planner geometry.
//
// Panda geometry used below (grasp frame, see test_gripper_collision.cpp): fingers z 0.0584 –
// 0.1129 (fingertips), palm top face z 0.066, TCP z 0.1034; at the pre-grasp opening (0.08 m)
// the pads' inner faces are at x = ±0.04 and the finger bodies reach x = ±0.071.
#include "graspldm_ros/generator/grasp_generation.h"
#include "graspldm_ros/generator/grasp_geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <vector>

#include "../support/box_cloud.h"

namespace graspldm_ros::generator {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kTcp = 0.1034;

core::GripperModel panda() { return core::GripperModel::load("panda", GRASPLDM_URDF_DIR); }

using test_support::boxSurface;

/// Top-down grasp (approach −z of the world, closing along world x) with its TCP at `tcp`.
core::Grasp topDown(const Eigen::Vector3d& tcp, double confidence = 0.5, double width = 0.04) {
  core::Grasp g;
  g.pose.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  g.pose.translation() = tcp + Eigen::Vector3d(0, 0, kTcp);
  g.width = width;
  g.confidence = confidence;
  return g;
}

core::Grasp withConfidence(double c, double tag = 0) {
  core::Grasp g;
  g.confidence = c;
  g.width = tag;  // identifies the grasp after sorting
  return g;
}

TEST(CloudChecks, FinitePointsDropsNanAndInf) {
  Eigen::Matrix3Xf cloud(3, 4);
  cloud << 1, kNaN, 3, 4,                               //
      1, 2, std::numeric_limits<float>::infinity(), 4,  //
      1, 2, 3, 4;
  const Eigen::Matrix3Xf finite = finitePoints(cloud);
  ASSERT_EQ(finite.cols(), 2);
  EXPECT_EQ(finite(0, 0), 1.0f);
  EXPECT_EQ(finite(0, 1), 4.0f);
}

TEST(CloudChecks, PrincipalExtentsOfABoxAreItsEdges) {
  const Eigen::Matrix3Xf box = boxSurface({0.3f, -0.2f, 0.1f}, {0.05f, 0.02f, 0.01f}, 0.002f);
  const Eigen::Vector3d e = principalExtents(box);
  EXPECT_NEAR(e[0], 0.10, 1e-4);
  EXPECT_NEAR(e[1], 0.04, 1e-4);
  EXPECT_NEAR(e[2], 0.02, 1e-4);
}

TEST(CloudChecks, DegenerateCloudsAreNamed) {
  EXPECT_EQ(cloudProblem(Eigen::Matrix3Xf(3, 0), 0, 64), "cloud is empty");

  const std::string nan = cloudProblem(Eigen::Matrix3Xf(3, 0), 500, 64);
  EXPECT_NE(nan.find("no finite points"), std::string::npos) << nan;
  EXPECT_NE(nan.find("500"), std::string::npos) << nan;

  const std::string few = cloudProblem(Eigen::Matrix3Xf::Random(3, 10), 10, 64);
  EXPECT_NE(few.find("10 finite points"), std::string::npos) << few;
  EXPECT_NE(few.find("64"), std::string::npos) << few;

  Eigen::Matrix3Xf same(3, 200);
  same.colwise() = Eigen::Vector3f(0.1f, 0.2f, 0.3f);
  same.row(0).array() += 0.001f * Eigen::RowVectorXf::LinSpaced(200, 0, 1).array();  // 1 mm
  const std::string identical = cloudProblem(same, 200, 64);
  EXPECT_NE(identical.find("within 1.0 mm"), std::string::npos) << identical;

  Eigen::Matrix3Xf line(3, 200);
  for (int i = 0; i < 200; ++i) line.col(i) = Eigen::Vector3f(1, 2, 2).normalized() * 0.001f * i;
  const std::string collinear = cloudProblem(line, 200, 64);
  EXPECT_NE(collinear.find("collinear"), std::string::npos) << collinear;

  const Eigen::Matrix3Xf box = boxSurface({0, 0, 0.05f}, {0.03f, 0.03f, 0.05f}, 0.005f);
  EXPECT_EQ(cloudProblem(box, box.cols(), 64), "");
  // A flat patch (a box face seen head-on) is fine: only collinear and point-like are rejected.
  Eigen::Matrix3Xf plane = box;
  plane.row(2).setZero();
  EXPECT_EQ(cloudProblem(plane, plane.cols(), 64), "");
}

TEST(Rounds, SeedsAreReproducibleAndDistinct) {
  EXPECT_EQ(roundSeed(42, 0), 42u);
  std::set<std::uint64_t> seeds;
  for (int r = 0; r < 50; ++r) {
    EXPECT_EQ(roundSeed(42, r), roundSeed(42, r));
    EXPECT_LE(roundSeed(42, r),
              static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
    seeds.insert(roundSeed(42, r));
  }
  EXPECT_EQ(seeds.size(), 50u);
  EXPECT_NE(roundSeed(42, 1), roundSeed(43, 1));
  EXPECT_LE(randomSeed(), static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
}

TEST(Rounds, MergeKeepsRoundOrder) {
  const auto merged =
      mergeRounds({{withConfidence(0.1, 1), withConfidence(0.2, 2)}, {}, {withConfidence(0.3, 3)}});
  ASSERT_EQ(merged.size(), 3u);
  EXPECT_EQ(merged[0].width, 1);
  EXPECT_EQ(merged[1].width, 2);
  EXPECT_EQ(merged[2].width, 3);
}

TEST(Ranking, SortIsDescendingStableWithNanLast) {
  std::vector<core::Grasp> g{withConfidence(0.2, 1), withConfidence(std::nan(""), 2),
                             withConfidence(0.9, 3), withConfidence(0.2, 4),
                             withConfidence(0.5, 5)};
  sortByConfidence(g);
  std::vector<double> order;
  for (const auto& x : g) order.push_back(x.width);
  EXPECT_EQ(order, (std::vector<double>{3, 5, 1, 4, 2}));
}

TEST(Ranking, ThresholdDropsLowAndNanKeepsOrder) {
  std::vector<core::Grasp> g{withConfidence(0.9, 1), withConfidence(0.5, 2),
                             withConfidence(0.49, 3), withConfidence(std::nan(""), 4),
                             withConfidence(0.7, 5)};
  std::vector<core::Grasp> all = g;
  EXPECT_EQ(applyThreshold(all, 0.0), 0u);  // 0 keeps everything, NaN included
  EXPECT_EQ(all.size(), 5u);
  EXPECT_EQ(applyThreshold(g, 0.5), 2u);
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].width, 1);
  EXPECT_EQ(g[1].width, 2);
  EXPECT_EQ(g[2].width, 5);
}

TEST(Options, InvalidOptionsAreRejected) {
  GenerationOptions o;
  EXPECT_NO_THROW(validateOptions(o));
  o.num_grasps = 0;
  EXPECT_THROW(validateOptions(o), GenerationError);
  o = {};
  o.sampling_rounds = 0;
  EXPECT_THROW(validateOptions(o), GenerationError);
  o = {};
  o.sampling_steps = 0;
  EXPECT_THROW(validateOptions(o), GenerationError);
  o = {};
  o.confidence_threshold = 1.5;
  EXPECT_THROW(validateOptions(o), GenerationError);
  o = {};
  o.critic_perturbation.count = -1;
  EXPECT_THROW(validateOptions(o), GenerationError);
  o = {};
  o.critic_perturbation.translation = -0.001;
  EXPECT_THROW(validateOptions(o), GenerationError);
  o = {};
  o.critic_perturbation.rotation_deg = 90.0;
  EXPECT_THROW(validateOptions(o), GenerationError);
  o = {};
  o.critic_perturbation.count = 16;
  EXPECT_NO_THROW(validateOptions(o));
}

TEST(Table, PoseFromPlanePutsZAlongTheNormal) {
  // Tilted plane through (0, 0, 0.1) with normal (0, 0.6, 0.8) (not unit-scaled on purpose).
  const Eigen::Vector3d n(0, 0.6, 0.8);
  const Eigen::Vector4d plane(0, 1.2, 1.6, -2.0 * n.dot(Eigen::Vector3d(0, 0, 0.1)));
  const Eigen::Isometry3d T = tablePoseFromPlane(plane);
  EXPECT_TRUE((T.linear() * Eigen::Vector3d::UnitZ()).isApprox(n, 1e-9));
  EXPECT_NEAR(n.dot(T.translation()), n.dot(Eigen::Vector3d(0, 0, 0.1)), 1e-12);
  EXPECT_THROW(tablePoseFromPlane(Eigen::Vector4d(0, 0, 0, 1)), GenerationError);
  EXPECT_THROW(tablePoseFromPlane(Eigen::Vector4d(0, 0, NAN, 1)), GenerationError);
}

class CollisionFilterTest : public ::testing::Test {
 protected:
  // A 4 cm cube resting on the table at the origin, sampled every 2.5 mm.
  SceneObstacles scene(bool with_table) const {
    SceneObstacles s;
    s.points = boxSurface({0, 0, 0.02f}, {0.02f, 0.02f, 0.02f}, 0.0025f);
    if (with_table) s.table = Eigen::Vector4d(0, 0, 1, 0);
    return s;
  }
  core::GripperModel gripper_ = panda();
};

TEST_F(CollisionFilterTest, StraddlingGraspIsFreeThroughTheBoxAndBelowTheTableCollide) {
  const CollisionFilter filter(gripper_, scene(true));
  const std::vector<core::Grasp> grasps{
      topDown({0, 0, 0.02}),              // fingers around the cube: free
      topDown({0, 0, 0.045}, 0.5, 0.04),  // higher: still free
      topDown({0.03, 0, 0.02}),           // shifted 3 cm: a finger inside the cube
      topDown({0.25, 0, 0.0}),            // fingertips 9.5 mm below the table
      topDown({0.25, 0, 0.02}),           // same spot, 1 cm above: free
  };
  const std::vector<bool> hit = filter.collides(grasps);
  EXPECT_EQ(hit, (std::vector<bool>{false, false, true, true, false}));

  // Without the table only the cube counts.
  const CollisionFilter no_table(gripper_, scene(false));
  EXPECT_EQ(no_table.collides(grasps), (std::vector<bool>{false, false, true, false, false}));
}

TEST_F(CollisionFilterTest, InvalidPosesCountAsCollidingAndFilterKeepsOrder) {
  const CollisionFilter filter(gripper_, scene(true));
  core::Grasp nan_pose = topDown({0, 0, 0.02});
  nan_pose.pose.translation().x() = std::nan("");
  std::vector<core::Grasp> grasps{topDown({0, 0, 0.02}, 0.9), nan_pose,
                                  topDown({0.03, 0, 0.02}, 0.7), topDown({0.25, 0, 0.02}, 0.6)};
  EXPECT_EQ(filter.filter(grasps), 2u);
  ASSERT_EQ(grasps.size(), 2u);
  EXPECT_DOUBLE_EQ(grasps[0].confidence, 0.9);
  EXPECT_DOUBLE_EQ(grasps[1].confidence, 0.6);

  // An empty scene still rejects the invalid pose.
  const CollisionFilter empty(gripper_, SceneObstacles{});
  EXPECT_EQ(empty.collides({topDown({0, 0, 0.02}), nan_pose}), (std::vector<bool>{false, true}));
}

TEST_F(CollisionFilterTest, ApproachCheckCatchesAWallBehindTheGrasp) {
  // Side grasp approaching along +x of the world, TCP at (0, 0, 0.1): the hand spans x from
  // −0.1034 (base) to +0.0095 (fingertips). A wall of points at x = −0.13 is 2.7 cm behind the
  // base: free at the grasp pose, but the 5 cm approach path runs through it.
  SceneObstacles wall;
  std::vector<Eigen::Vector3f> pts;
  for (float y = -0.15f; y <= 0.15f; y += 0.005f) {
    for (float z = 0.0f; z <= 0.25f; z += 0.005f) pts.emplace_back(-0.13f, y, z);
  }
  wall.points.resize(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i)
    wall.points.col(static_cast<Eigen::Index>(i)) = pts[i];
  core::Grasp side;
  side.pose.linear() << 0, 0, 1,  //
      1, 0, 0,                    //
      0, 1, 0;                    // columns: closing = world y, approach = world x
  side.pose.translation() = Eigen::Vector3d(-kTcp, 0, 0.1);
  side.width = 0.04;
  EXPECT_EQ(CollisionFilter(gripper_, wall).collides({side}), std::vector<bool>{false});
  CollisionFilterOptions approach;
  approach.check_approach = true;
  EXPECT_EQ(CollisionFilter(gripper_, wall, approach).collides({side}), std::vector<bool>{true});
}

TEST_F(CollisionFilterTest, TiltedTableFromPlaneCoefficients) {
  // Table tilted 30° about x through the origin: a grasp whose fingertips dip below it collides.
  const double a = M_PI / 6;
  SceneObstacles s;
  s.table = Eigen::Vector4d(0, -std::sin(a), std::cos(a), 0);
  const CollisionFilter filter(gripper_, s);
  // Approaching along −normal, TCP 5 mm / 20 mm above the plane.
  const Eigen::Vector3d normal(0, -std::sin(a), std::cos(a));
  auto along_normal = [&](double height) {
    core::Grasp g;
    g.pose.linear() =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), -normal).toRotationMatrix();
    g.pose.translation() = normal * (height + kTcp);
    g.width = 0.04;
    return g;
  };
  EXPECT_EQ(filter.collides({along_normal(0.005), along_normal(0.02)}),
            (std::vector<bool>{true, false}));
}

TEST(Geometry, OutlineFollowsTheGripper) {
  const core::GripperModel gripper = panda();
  const OutlineDimensions d = outlineDimensions(gripper);
  EXPECT_NEAR(d.palm, 0.0584, 2e-3);
  EXPECT_NEAR(d.fingertip, 0.1129, 1e-3);

  const core::Grasp g = topDown({0.1, 0.2, 0.05}, 0.8, 0.06);
  const auto segments = gripperOutline(g, d);
  ASSERT_EQ(segments.size(), 4u);
  EXPECT_TRUE(segments[0].first.isApprox(g.pose.translation()));  // stem starts at the base
  // Fingers 6 cm apart (world x), tips at the TCP height minus (fingertip − TCP depth).
  EXPECT_NEAR((segments[2].second - segments[3].second).norm(), 0.06, 1e-9);
  EXPECT_NEAR(segments[2].second.z(), 0.05 - (d.fingertip - kTcp), 1e-9);
  EXPECT_NEAR((segments[1].first - segments[1].second).norm(), 0.06, 1e-9);
}

TEST(Geometry, ConfidenceColourRunsRedYellowGreen) {
  EXPECT_TRUE(confidenceColour(0.0).isApprox(Eigen::Vector3f(1, 0, 0)));
  EXPECT_TRUE(confidenceColour(0.5).isApprox(Eigen::Vector3f(1, 1, 0)));
  EXPECT_TRUE(confidenceColour(1.0).isApprox(Eigen::Vector3f(0, 1, 0)));
  EXPECT_TRUE(confidenceColour(2.0).isApprox(Eigen::Vector3f(0, 1, 0)));
  EXPECT_TRUE(confidenceColour(std::nan("")).isApprox(Eigen::Vector3f(0.5f, 0.5f, 0.5f)));
}

TEST(Geometry, PlannerGraspCarriesMoveItFields) {
  const core::GripperModel gripper = panda();
  const core::Grasp g = topDown({0.1, 0.2, 0.05}, 0.8, 0.03);
  const PlannerGrasp p = toPlannerGrasp(g, gripper, "grasp_0");
  EXPECT_EQ(p.id, "grasp_0");
  EXPECT_DOUBLE_EQ(p.grasp_quality, 0.8);
  EXPECT_TRUE(p.tcp_pose.translation().isApprox(Eigen::Vector3d(0.1, 0.2, 0.05), 1e-12));
  EXPECT_TRUE(p.pre_grasp_approach_direction.isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_GE(p.pre_grasp_approach_desired_distance, p.pre_grasp_approach_min_distance);
  EXPECT_DOUBLE_EQ(p.pre_grasp_posture.at("panda_finger_joint1"), 0.04);  // fully open
  EXPECT_DOUBLE_EQ(p.grasp_posture.at("panda_finger_joint1"), 0.015);     // width / 2
  EXPECT_DOUBLE_EQ(p.grasp_posture.at("panda_finger_joint2"), 0.015);
  EXPECT_GT(p.max_contact_force, 0.0);
  // A width beyond the gripper is clamped for the posture.
  core::Grasp wide = g;
  wide.width = 0.2;
  EXPECT_DOUBLE_EQ(toPlannerGrasp(wide, gripper, "w").grasp_posture.at("panda_finger_joint1"),
                   0.04);
}

// The request fields of ~generate_grasps: 0 keeps the node's default, negative, non-finite and
// out-of-limit values are refused with the field and the limit named (they used to fall back
// to the defaults silently, or to run for minutes).
TEST(RequestFields, ZeroKeepsTheDefaultAndBadValuesAreRefusedWithTheLimitNamed) {
  GenerationOptions defaults;
  defaults.num_grasps = 100;
  defaults.sampling_rounds = 2;
  RequestLimits limits;
  const GenerationOptions same = applyRequest(defaults, {}, limits);
  EXPECT_EQ(same.num_grasps, 100);
  EXPECT_EQ(same.sampling_steps, 10);
  EXPECT_EQ(same.sampling_rounds, 2);
  EXPECT_DOUBLE_EQ(same.time_budget_s, 10.0);

  const GenerationOptions set = applyRequest(defaults, {30, 20, 3, 0.25}, limits);
  EXPECT_EQ(set.num_grasps, 30);
  EXPECT_EQ(set.sampling_steps, 20);
  EXPECT_EQ(set.sampling_rounds, 3);
  EXPECT_DOUBLE_EQ(set.confidence_threshold, 0.25);

  auto message = [&](RequestFields fields) {
    try {
      applyRequest(defaults, fields, limits);
    } catch (const GenerationError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message({1000000000, 0, 0, 0}),
            "num_grasps 1000000000 is above the limit of 1000 (~max_grasps)");
  EXPECT_EQ(message({0, 1000000, 0, 0}),
            "sampling_steps 1000000 is above the limit of 100 (~max_sampling_steps)");
  EXPECT_EQ(message({0, 0, 1000000, 0}),
            "sampling_rounds 1000000 is above the limit of 16 (~max_sampling_rounds)");
  EXPECT_EQ(message({-5, 0, 0, 0}), "num_grasps -5 is negative (0 = the node's default, 100)");
  EXPECT_EQ(message({0, -1, 0, 0}), "sampling_steps -1 is negative (0 = the node's default, 10)");
  EXPECT_EQ(message({0, 0, -2, 0}), "sampling_rounds -2 is negative (0 = the node's default, 2)");
  EXPECT_EQ(message({0, 0, 0, std::nan("")}),
            "confidence_threshold nan is not in [0, 1] (0 = the node's default)");
  EXPECT_NE(message({0, 0, 0, -0.5}).find("not in [0, 1]"), std::string::npos);
  EXPECT_NE(message({0, 0, 0, INFINITY}).find("not in [0, 1]"), std::string::npos);
  EXPECT_EQ(message({1000, 100, 16, 1.0}), "");  // the limits themselves are allowed

  limits.max_grasps = 50;  // a node default above its own limit is refused too
  EXPECT_EQ(message({}), "the default num_grasps 100 is above the limit of 50 (~max_grasps)");
}

TEST(RequestFields, NonFiniteGraspsAreDroppedAndCounted) {
  std::vector<core::Grasp> grasps{withConfidence(0.9, 1), withConfidence(0.8, 2),
                                  withConfidence(0.7, 3), withConfidence(0.6, 4),
                                  withConfidence(0.5, 5), withConfidence(0.4, 6)};
  grasps[1].pose.translation().x() = kNaN;
  grasps[2].width = INFINITY;
  grasps[3].confidence = kNaN;
  grasps[4].qualities["epsilon"] = kNaN;
  grasps[5].pose.linear() *= 2.0;  // finite, but not a rotation
  EXPECT_FALSE(isFiniteGrasp(grasps[1]));
  EXPECT_TRUE(isFiniteGrasp(grasps[0]));
  EXPECT_EQ(dropNonFinite(grasps), 5u);
  ASSERT_EQ(grasps.size(), 1u);
  EXPECT_DOUBLE_EQ(grasps[0].confidence, 0.9);
}

}  // namespace
}  // namespace graspldm_ros::generator
