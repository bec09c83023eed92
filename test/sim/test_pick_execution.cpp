// Pick execution in the simulated world (ROS-free): a free-floating Panda / WidowX gripper runs
// VGN's protocol (pre-grasp, approach, close, lift) on a cube on the table; successes lift the
// cube and name it, misses and collisions are reported with their reason, the world is left
// without gripper bodies, and the same world state gives the same result.
#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include <yaml-cpp/yaml.h>

#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh_primitives.h"
#include "graspldm_ros/sim/pick_execution.h"
#include "graspldm_ros/sim/sim_world.h"

namespace graspldm_ros::sim {
namespace {

const Eigen::Vector3d kCubeCentreXY(0.15, 0.15, 0.0);

core::GripperModel gripper(const std::string& name) {
  return core::GripperModel::load(name, GRASPLDM_URDF_DIR);
}

/// A world with the table and one cube of edge `edge` resting at (0.15, 0.15).
std::unique_ptr<SimWorld> cubeWorld(double edge) {
  auto world = std::make_unique<SimWorld>();
  ObjectSpec spec;
  spec.type = "cube";
  spec.mesh =
      std::make_shared<const core::Mesh>(core::makeBox(Eigen::Vector3d::Constant(0.5 * edge)));
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = kCubeCentreXY + Eigen::Vector3d(0, 0, 0.5 * edge);
  world->addObject(spec, pose);
  world->step(0.25);  // settle the contact with the table
  return world;
}

/// Top-down grasp (approach −z, closing along world x) with the TCP at `tcp`.
core::Grasp topDown(const core::GripperModel& g, const Eigen::Vector3d& tcp) {
  core::Grasp grasp;
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d::UnitX();
  r.col(2) = -Eigen::Vector3d::UnitZ();
  r.col(1) = r.col(2).cross(r.col(0));
  grasp.pose.linear() = r;
  grasp.pose.translation() = tcp - g.tcpDepth() * r.col(2);
  grasp.width = g.maxOpening();
  return grasp;
}

int numBodies(SimWorld& world) { return world.dynamicsWorld().getNumCollisionObjects(); }
int numConstraints(SimWorld& world) { return world.dynamicsWorld().getNumConstraints(); }

TEST(PickExecution, PandaTopDownGraspLiftsTheCube) {
  auto world = cubeWorld(0.05);
  const core::GripperModel panda = gripper("panda");
  const PickSimulator executor(panda);
  const int bodies = numBodies(*world), constraints = numConstraints(*world);
  const double z0 = world->objectPose("object_1").translation().z();
  const double t0 = world->simTime();

  const PickResult r =
      executor.execute(*world, topDown(panda, kCubeCentreXY + Eigen::Vector3d(0, 0, 0.025)));
  EXPECT_TRUE(r.success) << r.reason;
  EXPECT_EQ(r.outcome, PickResult::Outcome::kSuccess);
  EXPECT_EQ(r.object_name, "object_1");
  EXPECT_EQ(r.reason, "grasped object_1");
  // Held at the end of the 10 cm lift.
  EXPECT_NEAR(r.grasped_pose.translation().z() - z0, 0.10, 0.01);
  EXPECT_NEAR(r.final_opening, 0.05, 0.003);
  // Closed on the cube before the lift; the cube sat still while the hand came down.
  EXPECT_NEAR(r.closed_opening, 0.05, 0.003);
  EXPECT_EQ(r.closed_on, "object_1");
  EXPECT_LT(r.approach_shift, 1e-3);
  EXPECT_NEAR(r.approach_time, 0.5, 0.01);  // 5 cm at 0.1 m/s
  EXPECT_GT(r.close_time, 0.05);
  EXPECT_LE(r.close_time, 0.5 + 1e-9);
  EXPECT_NEAR(r.lift_time, 1.0, 0.01);
  EXPECT_NEAR(world->simTime() - t0, r.sim_time, 1e-9);  // the world stepped along
  // The gripper left the world; the cube (not removed) is still there and falls back.
  EXPECT_EQ(numBodies(*world), bodies);
  EXPECT_EQ(numConstraints(*world), constraints);
  ASSERT_TRUE(world->hasObject("object_1"));
  world->step(1.0);
  EXPECT_NEAR(world->objectPose("object_1").translation().z(), z0, 0.005);
}

TEST(PickExecution, RemovesTheGraspedObjectWhenAsked) {
  auto world = cubeWorld(0.05);
  const core::GripperModel panda = gripper("panda");
  const PickSimulator executor(panda);
  const PickResult r =
      executor.execute(*world, topDown(panda, kCubeCentreXY + Eigen::Vector3d(0, 0, 0.025)), true);
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_TRUE(r.object_removed);
  EXPECT_EQ(world->numObjects(), 0u);
  EXPECT_EQ(numBodies(*world), 1);  // the table
}

TEST(PickExecution, GraspBesideTheCubeClosesOnAir) {
  auto world = cubeWorld(0.05);
  const core::GripperModel panda = gripper("panda");
  const PickSimulator executor(panda);
  const Eigen::Isometry3d before = world->objectPose("object_1");
  const PickResult r =
      executor.execute(*world, topDown(panda, kCubeCentreXY + Eigen::Vector3d(0, 0.10, 0.025)));
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.outcome, PickResult::Outcome::kClosedOnAir) << r.reason;
  EXPECT_EQ(r.reason, "fingers closed on air");
  EXPECT_TRUE(r.object_name.empty());
  EXPECT_LT(r.final_opening, 0.002);
  // Empty already before the lift: nothing between the pads, not an object that slipped out.
  EXPECT_LT(r.closed_opening, 0.002);
  EXPECT_TRUE(r.closed_on.empty());
  EXPECT_LT((world->objectPose("object_1").translation() - before.translation()).norm(), 1e-3);
}

TEST(PickExecution, WidowXClosingBesideTheCubeClosesOnAir) {
  // The WidowX's pads stop 12 mm apart: an empty close is "on air", not an object dropped
  // (the opening limit counts from the closed opening, 16.4 mm here).
  auto world = cubeWorld(0.035);
  const core::GripperModel widowx = gripper("widowx");
  const PickSimulator executor(widowx);
  EXPECT_NEAR(executor.successOpening(), 0.012 + 0.1 * (0.056 - 0.012), 5e-4);
  const PickResult r =
      executor.execute(*world, topDown(widowx, kCubeCentreXY + Eigen::Vector3d(0, 0.10, 0.02)));
  EXPECT_EQ(r.outcome, PickResult::Outcome::kClosedOnAir) << r.reason;
  EXPECT_NEAR(r.final_opening, widowx.minOpening(), 0.001);
}

TEST(PickExecution, PreGraspInsideTheCubeIsACollision) {
  auto world = cubeWorld(0.05);
  const core::GripperModel panda = gripper("panda");
  const PickSimulator executor(panda);
  const int bodies = numBodies(*world);
  const double t0 = world->simTime();
  // TCP 4 cm beside the centre and 5 cm under it: at the pre-grasp (5 cm back = up) the −x
  // finger is inside the cube.
  const PickResult r =
      executor.execute(*world, topDown(panda, kCubeCentreXY + Eigen::Vector3d(0.04, 0, -0.025)));
  EXPECT_EQ(r.outcome, PickResult::Outcome::kCollisionAtPreGrasp) << r.reason;
  EXPECT_EQ(r.reason, "collision at pre-grasp with object_1");
  EXPECT_EQ(r.contact_name, "object_1");
  EXPECT_EQ(r.steps, 0);
  EXPECT_EQ(world->simTime(), t0);
  EXPECT_EQ(numBodies(*world), bodies);
}

TEST(PickExecution, FingerHittingTheCubeStopsTheApproach) {
  auto world = cubeWorld(0.05);
  const core::GripperModel panda = gripper("panda");
  const PickResult r = PickSimulator(panda).execute(
      *world, topDown(panda, kCubeCentreXY + Eigen::Vector3d(0.03, 0, 0.025)));
  EXPECT_EQ(r.outcome, PickResult::Outcome::kCollisionDuringApproach) << r.reason;
  EXPECT_EQ(r.reason, "collision during approach with object_1");
  EXPECT_GT(r.approach_distance, 0.0);
  EXPECT_LT(r.approach_distance, 0.05);
  EXPECT_EQ(r.close_time, 0.0);

  // With the rule off the gripper goes on (and closes on the edge it pushed).
  PickExecutionParams ignore;
  ignore.approach_contact = PickExecutionParams::ApproachContact::kIgnore;
  auto world2 = cubeWorld(0.05);
  const PickResult r2 =
      PickSimulator(panda, ignore)
          .execute(*world2, topDown(panda, kCubeCentreXY + Eigen::Vector3d(0.03, 0, 0.025)));
  EXPECT_NE(r2.outcome, PickResult::Outcome::kCollisionDuringApproach);
  EXPECT_NEAR(r2.approach_distance, 0.05, 1e-9);
}

TEST(PickExecution, TableUnderTheFingertipsIsACollision) {
  auto world = cubeWorld(0.05);
  const core::GripperModel panda = gripper("panda");
  const PickResult r = PickSimulator(panda).execute(
      *world, topDown(panda, kCubeCentreXY + Eigen::Vector3d(0, 0.12, 0.002)));
  EXPECT_EQ(r.outcome, PickResult::Outcome::kCollisionDuringApproach) << r.reason;
  EXPECT_EQ(r.contact_name, "table");
  EXPECT_EQ(r.reason, "collision during approach with the table");
}

TEST(PickExecution, WidowXLiftsASmallCube) {
  // 3.5 cm: well inside the WidowX pads' 12-56 mm opening (the URDF's pads, 9 mm inside the
  // finger joints), squeezed by the 5 N fingers and lifted.
  const double edge = 0.035;
  auto world = cubeWorld(edge);
  const core::GripperModel widowx = gripper("widowx");
  const double z0 = world->objectPose("object_1").translation().z();
  const PickResult r = PickSimulator(widowx).execute(
      *world, topDown(widowx, kCubeCentreXY + Eigen::Vector3d(0, 0, 0.02)));
  EXPECT_TRUE(r.success) << r.reason;
  EXPECT_EQ(r.object_name, "object_1");
  EXPECT_NEAR(r.grasped_pose.translation().z() - z0, 0.10, 0.01);
  EXPECT_NEAR(r.final_opening, edge, 0.003);
}

TEST(PickExecution, PandaHoldsTheBallAtItsEquator) {
  // A 6 cm sphere: with the URDF's 100 N per finger Bullet squeezes it out of the pads; the
  // default 20 N cap and 150 solver iterations hold it (config/tools/pick_execution.yaml).
  auto world = std::make_unique<SimWorld>();
  ObjectSpec spec;
  spec.type = "sphere";
  spec.mesh = std::make_shared<const core::Mesh>(core::makeIcosphere(0.03, 3));
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = kCubeCentreXY + Eigen::Vector3d(0, 0, 0.031);
  world->addObject(spec, pose);
  world->step(0.5);
  const Eigen::Vector3d centre = world->objectPose("object_1").translation();
  const core::GripperModel panda = gripper("panda");
  const PickResult r = PickSimulator(panda).execute(*world, topDown(panda, centre));
  EXPECT_TRUE(r.success) << r.reason;
  EXPECT_NEAR(r.final_opening, 0.06, 0.004);
  EXPECT_NEAR(r.grasped_pose.translation().z() - centre.z(), 0.10, 0.01);
}

TEST(PickExecution, SameWorldStateGivesTheSameResult) {
  const core::GripperModel panda = gripper("panda");
  const PickSimulator executor(panda);
  // Slightly off-centre and turned, so contacts are not symmetric.
  core::Grasp grasp = topDown(panda, kCubeCentreXY + Eigen::Vector3d(0.004, -0.003, 0.02));
  grasp.pose.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * grasp.pose.linear();
  auto a = cubeWorld(0.05);
  auto b = cubeWorld(0.05);
  const PickResult ra = executor.execute(*a, grasp);
  const PickResult rb = executor.execute(*b, grasp);
  EXPECT_EQ(ra.outcome, rb.outcome);
  EXPECT_EQ(ra.reason, rb.reason);
  EXPECT_EQ(ra.steps, rb.steps);
  EXPECT_EQ(ra.final_opening, rb.final_opening);
  EXPECT_TRUE(ra.grasped_pose.isApprox(rb.grasped_pose, 0.0));
  a->step(0.5);
  b->step(0.5);
  EXPECT_TRUE(a->objectPose("object_1").isApprox(b->objectPose("object_1"), 0.0));
}

TEST(PickExecution, InvalidGraspIsReportedNotThrown) {
  auto world = cubeWorld(0.05);
  const core::GripperModel panda = gripper("panda");
  core::Grasp grasp = topDown(panda, kCubeCentreXY);
  grasp.pose.translation().x() = std::nan("");
  const PickResult r = PickSimulator(panda).execute(*world, grasp);
  EXPECT_EQ(r.outcome, PickResult::Outcome::kInvalidGrasp);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(numBodies(*world), 2);
}

TEST(PickExecutionParams, YamlFileHasTheDefaults) {
  const PickExecutionParams file = PickExecutionParams::fromYaml(
      std::string(GRASPLDM_URDF_DIR) + "/../config/tools/pick_execution.yaml");
  const PickExecutionParams d;
  EXPECT_EQ(file.pre_grasp_distance, d.pre_grasp_distance);
  EXPECT_EQ(file.approach_speed, d.approach_speed);
  EXPECT_EQ(file.approach_contact, d.approach_contact);
  EXPECT_EQ(file.lift_mode, d.lift_mode);
  EXPECT_EQ(file.lift_distance, d.lift_distance);
  EXPECT_EQ(file.close_duration, d.close_duration);
  EXPECT_EQ(file.gripper.finger_force, d.gripper.finger_force);
  EXPECT_EQ(file.gripper.max_finger_force, d.gripper.max_finger_force);
  EXPECT_EQ(d.gripper.max_finger_force, 20.0);
  EXPECT_EQ(file.solver_iterations, d.solver_iterations);
  EXPECT_EQ(file.min_opening_fraction, d.min_opening_fraction);
  EXPECT_EQ(file.hold_duration, d.hold_duration);

  const PickExecutionParams p = PickExecutionParams::fromYamlString(
      "motion: {lift_mode: retreat, approach_contact: ignore}\nfingers: {close_duration: 0.8}");
  EXPECT_EQ(p.lift_mode, PickExecutionParams::LiftMode::kRetreat);
  EXPECT_EQ(p.approach_contact, PickExecutionParams::ApproachContact::kIgnore);
  EXPECT_EQ(p.close_duration, 0.8);
  EXPECT_THROW(PickExecutionParams::fromYamlString("motion: {lift_mode: sideways}"),
               PickExecutionError);
  EXPECT_THROW(PickExecutionParams::fromYamlString("fingers: {close_duration: -1}"),
               PickExecutionError);
  try {
    PickExecutionParams::fromYamlString("motion: {approach_speed: fast}");
    FAIL();
  } catch (const PickExecutionError& e) {
    EXPECT_NE(std::string(e.what()).find("approach_speed"), std::string::npos) << e.what();
  }
}

/// The message of the PickExecutionError that parsing `yaml` throws, or "(no error)".
std::string pickError(const std::string& yaml) {
  try {
    PickExecutionParams::fromYamlString(yaml);
  } catch (const PickExecutionError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(PickExecution, YamlRejectsUnknownKeysAndWrongTypes) {
  EXPECT_EQ(pickError("motion: {lift_mode: vgn}\nfinger: {open_fully: true}\n"),
            "pick execution parameters (string):2: unknown key 'finger' (did you mean 'fingers'?)");
  EXPECT_EQ(pickError("motion:\n  lift_mode: vgn\n  lift_mod: retreat\n"),
            "pick execution parameters (string):3: unknown key 'motion.lift_mod' (did you mean "
            "'lift_mode'?)");
  EXPECT_EQ(pickError("fingers:\n  open_fully: no\n  close_duration: half\n"),
            "pick execution parameters (string):3: 'fingers.close_duration' must be a number, got "
            "'half'");
  EXPECT_EQ(
      pickError("world: {solver_iterations: 1.5}\n"),
      "pick execution parameters (string):1: 'world.solver_iterations' must be an integer, got "
      "'1.5'");
  EXPECT_EQ(
      pickError("fingers: {open_fully: 1}\n"),
      "pick execution parameters (string):1: 'fingers.open_fully' must be true or false, got '1'");
  EXPECT_EQ(pickError("hold_duration: 0.2\n"), "(no error)");  // flat keys: no sections
  // A map inside another config: the key path starts at the map's key.
  const YAML::Node inline_map = YAML::Load("pick:\n  motion: {lift_mode: vgn, speed: 1}\n")["pick"];
  try {
    PickExecutionParams::fromYamlNode(inline_map, "declutter.yaml", "pick");
    ADD_FAILURE() << "no error for pick.motion.speed";
  } catch (const PickExecutionError& e) {
    EXPECT_STREQ(e.what(),
                 "pick execution parameters declutter.yaml:2: unknown key 'pick.motion.speed'");
  }
  try {
    PickExecutionParams::fromYaml("/nonexistent/pick.yaml");
    ADD_FAILURE() << "no error for a missing file";
  } catch (const PickExecutionError& e) {
    EXPECT_STREQ(e.what(),
                 "pick execution parameters /nonexistent/pick.yaml: cannot read the file "
                 "(missing or unreadable)");
  }
}

}  // namespace
}  // namespace graspldm_ros::sim
