// The combined evaluator on real geometry: a generated box with known answers and the shared
// ACRONYM Mug, whose grasps are checked for thread-independence and table handling.
#include <cmath>

#include <gtest/gtest.h>

#include "../support/acronym_example.h"
#include "../support/temp_dir.h"

#include "graspldm_ros/core/mesh_primitives.h"
#include "graspldm_ros/data/acronym_file.h"
#include "graspldm_ros/evaluator/grasp_evaluator.h"

namespace ge = graspldm_ros::evaluator;
namespace gc = graspldm_ros::core;
namespace gd = graspldm_ros::data;

namespace {

using graspldm_ros::test_support::kAcronymDir;
const std::string& kMugFile = graspldm_ros::test_support::kAcronymMugFile;

/// Top-down grasp (approach −z of the object frame) with the TCP at `tcp`, closing along x.
gc::Grasp topDown(const gc::GripperModel& gripper, const Eigen::Vector3d& tcp, double width) {
  gc::Grasp grasp;
  grasp.pose.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  grasp.pose.translation() = tcp - grasp.pose.linear().col(2) * gripper.tcpDepth();
  grasp.width = width;
  return grasp;
}

class GraspEvaluatorTest : public ::testing::Test {
 protected:
  GraspEvaluatorTest() : panda_(gc::GripperModel::load("panda", GRASPLDM_URDF_DIR)) {}
  gc::GripperModel panda_;
};

}  // namespace

TEST_F(GraspEvaluatorTest, BoxCentredGraspSucceedsAndIsInForceClosure) {
  ge::GraspEvaluator evaluator(panda_);
  // 4 cm across the closing axis, 5 cm deep, 6 cm tall.
  const auto box = evaluator.addObject("box", gc::makeBox(Eigen::Vector3d(0.02, 0.025, 0.03)));
  const gc::Grasp centred = topDown(panda_, Eigen::Vector3d(0, 0, 0.015), 0.08);
  const auto results = evaluator.evaluate(*box, {centred});
  ASSERT_EQ(results.size(), 1u);
  const ge::GraspEvaluation& r = results[0];
  EXPECT_TRUE(r.valid) << r.message;
  EXPECT_TRUE(r.collision_free) << r.message;
  EXPECT_TRUE(r.physics_run);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_TRUE(r.contacts_found);
  EXPECT_TRUE(r.antipodal);
  EXPECT_TRUE(r.force_closure);
  EXPECT_GT(r.epsilon, 0.0);
  EXPECT_NEAR(r.distance_to_center, 0.015, 1e-3);  // grasp axis 1.5 cm above the COM
}

TEST_F(GraspEvaluatorTest, CollidingAndInvalidGraspsAreReportedNotThrown) {
  ge::GraspEvaluator evaluator(panda_);
  const auto box = evaluator.addObject("box", gc::makeBox(Eigen::Vector3d(0.02, 0.025, 0.03)));
  // Palm 1 cm inside the box top.
  const gc::Grasp deep = topDown(panda_, Eigen::Vector3d(0, 0, 0.03 + 0.066 - 0.1034 - 0.01), 0.08);
  gc::Grasp nan = topDown(panda_, Eigen::Vector3d(0, 0, 0.015), 0.08);
  nan.pose.translation().x() = std::nan("");
  gc::Grasp wide = topDown(panda_, Eigen::Vector3d(0, 0, 0.015), 0.2);
  const gc::Grasp air = topDown(panda_, Eigen::Vector3d(0.2, 0, 0.015), 0.08);
  const auto results = evaluator.evaluate(*box, {deep, nan, wide, air});
  ASSERT_EQ(results.size(), 4u);
  EXPECT_TRUE(results[0].valid);
  EXPECT_FALSE(results[0].collision_free);
  EXPECT_FALSE(results[0].success);
  EXPECT_NE(results[0].message.find("collides"), std::string::npos) << results[0].message;
  EXPECT_FALSE(results[1].valid);
  EXPECT_NE(results[1].message.find("non-finite"), std::string::npos) << results[1].message;
  EXPECT_FALSE(results[2].valid);
  EXPECT_NE(results[2].message.find("width"), std::string::npos) << results[2].message;
  EXPECT_TRUE(results[3].valid);
  EXPECT_TRUE(results[3].collision_free);
  EXPECT_FALSE(results[3].success);
  EXPECT_FALSE(results[3].contacts_found);
}

TEST_F(GraspEvaluatorTest, TableBlocksGraspsBelowItsSurface) {
  ge::GraspEvaluator evaluator(panda_);
  const auto box = evaluator.addObject("box", gc::makeBox(Eigen::Vector3d(0.02, 0.025, 0.03)));
  ge::EvaluationRequest request;
  request.object_pose.translation() = Eigen::Vector3d(0.3, 0.1, 0.03);  // resting on the table
  request.with_table = true;
  request.run_physics = false;
  // TCP 1.5 cm above the table: fingertips (≈ 0.9 cm below the TCP) stay clear.
  const gc::Grasp high = topDown(panda_, Eigen::Vector3d(0.3, 0.1, 0.04), 0.08);
  // TCP at 0.5 cm: fingertips go through the table.
  const gc::Grasp low = topDown(panda_, Eigen::Vector3d(0.3, 0.1, 0.005), 0.08);
  const auto results = evaluator.evaluate(*box, {high, low}, request);
  EXPECT_TRUE(results[0].collision_free) << results[0].message;
  EXPECT_TRUE(results[0].force_closure);
  EXPECT_FALSE(results[1].collision_free);
  EXPECT_NE(results[1].message.find("table"), std::string::npos) << results[1].message;
  EXPECT_FALSE(results[0].physics_run);
}

TEST_F(GraspEvaluatorTest, MugResultsDoNotDependOnThreadsAndLoadOnce) {
  const gd::AcronymGrasps file = gd::readAcronym(kMugFile);
  std::vector<gc::Grasp> grasps;
  for (std::size_t i = 0; i < 40; ++i) {
    gc::Grasp g;
    g.pose = gc::isometryFromMatrix(file.transforms[i * 50]);
    g.width = 2.0 * file.gripper_configuration[0];
    grasps.push_back(g);
  }
  ge::EvaluatorConfig one;
  one.threads = 1;
  ge::EvaluatorConfig two = one;
  two.threads = 2;
  ge::GraspEvaluator serial(panda_, one), parallel(panda_, two);
  const std::string mesh = file.object.meshPath(kAcronymDir);
  const auto a = serial.loadObject(mesh, file.object.scale);
  EXPECT_EQ(serial.loadObject(mesh, file.object.scale).get(), a.get());  // cached
  const auto b = parallel.loadObject(mesh, file.object.scale);
  const auto ra = serial.evaluate(*a, grasps);
  const auto rb = parallel.evaluate(*b, grasps);
  ASSERT_EQ(ra.size(), rb.size());
  int successes = 0;
  for (std::size_t i = 0; i < ra.size(); ++i) {
    EXPECT_EQ(ra[i].success, rb[i].success) << i;
    EXPECT_EQ(ra[i].collision_free, rb[i].collision_free) << i;
    EXPECT_EQ(ra[i].motion_shaking_linear, rb[i].motion_shaking_linear) << i;
    EXPECT_EQ(ra[i].epsilon, rb[i].epsilon) << i;
    successes += ra[i].success;
  }
  // FleX labels 64.5 % of the file successful; a working evaluator finds many, not all or none.
  EXPECT_GT(successes, 8);
  EXPECT_LT(successes, 40);
}

TEST_F(GraspEvaluatorTest, BrokenMeshesGiveClearErrors) {
  ge::GraspEvaluator evaluator(panda_);
  EXPECT_THROW(evaluator.loadObject("/nonexistent/mesh.obj"), gc::MeshError);
  Eigen::Matrix3Xd v(3, 3);
  v << 0, 1, 0, 0, 0, 1, 0, 0, 0;
  Eigen::Matrix3Xi t(3, 1);
  t << 0, 1, 2;
  try {
    evaluator.addObject("sheet", gc::Mesh::fromArrays(v, t));
    FAIL() << "an open mesh was accepted";
  } catch (const gc::MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("closed"), std::string::npos) << e.what();
  }
}

// Mug grasps with clear outcomes. 41, 48 and 113 are FleX successes that this evaluator (old and
// current protocol) holds with under 3 mm of object motion while closing and 2 mm while shaking.
// Moved 30 cm away the same grasp closes on air; moved 4 cm along its closing axis, one open
// finger sits where the held wall was and the pre-grasp check reports the collision.
TEST_F(GraspEvaluatorTest, MugFirmGraspsHoldAirGraspsFailWallGraspsCollide) {
  const gd::AcronymGrasps file = gd::readAcronym(kMugFile);
  ASSERT_TRUE(file.hasQuality("flex", gd::kObjectInGripper));
  const auto& flex = file.quality("flex", gd::kObjectInGripper).values;
  ge::EvaluatorConfig config;
  config.density = file.object.density;
  config.friction = file.object.friction;
  ge::GraspEvaluator evaluator(panda_, config);
  const auto mug = evaluator.loadObject(file.object.meshPath(kAcronymDir), file.object.scale);
  auto grasp = [&](std::size_t index) {
    gc::Grasp g;
    g.pose = gc::isometryFromMatrix(file.transforms[index]);
    g.width = 2.0 * file.gripper_configuration[0];
    return g;
  };
  std::vector<gc::Grasp> batch;
  for (const std::size_t i : {41u, 48u, 113u}) {
    ASSERT_EQ(flex[i], 1.0) << i;
    batch.push_back(grasp(i));
  }
  gc::Grasp air = grasp(48);
  air.pose.translation() += Eigen::Vector3d(0.3, 0.0, 0.0);
  batch.push_back(air);
  gc::Grasp wall = grasp(48);
  wall.pose.translation() += wall.pose.linear().col(0) * 0.04;
  batch.push_back(wall);

  const auto r = evaluator.evaluate(*mug, batch);
  ASSERT_EQ(r.size(), 5u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_TRUE(r[k].collision_free) << k << ": " << r[k].message;
    EXPECT_TRUE(r[k].success) << k << ": " << r[k].message;
    EXPECT_TRUE(r[k].contacts_found) << k;
    EXPECT_LT(r[k].motion_shaking_linear, 0.005) << k;
  }
  EXPECT_TRUE(r[3].collision_free) << r[3].message;
  EXPECT_TRUE(r[3].physics_run);
  EXPECT_FALSE(r[3].success);
  EXPECT_FALSE(r[3].contacts_found);
  EXPECT_NE(r[3].message.find("air"), std::string::npos) << r[3].message;
  EXPECT_FALSE(r[4].collision_free);
  EXPECT_FALSE(r[4].success);
  EXPECT_FALSE(r[4].physics_run);
  EXPECT_NE(r[4].message.find("collides"), std::string::npos) << r[4].message;
}

// Loaded objects are kept within EvaluatorConfig::cache_bytes (each distinct scale of a file is
// its own object), least recently used out first; objects registered in memory stay.
TEST_F(GraspEvaluatorTest, ObjectCacheStaysWithinItsBudget) {
  graspldm_ros::test_support::TempDir dir("evaluator_cache");
  const std::string box = dir.file("box.obj");
  gc::makeBox(Eigen::Vector3d(0.02, 0.03, 0.04), 2).save(box);

  ge::EvaluatorConfig unbounded;
  ge::GraspEvaluator probe(panda_, unbounded);
  const std::size_t one = probe.loadObject(box, 1.0)->bytes;
  ASSERT_GT(one, 1000u);

  ge::EvaluatorConfig config;
  config.cache_bytes = 3 * one + one / 2;  // room for three boxes
  ge::GraspEvaluator evaluator(panda_, config);
  const auto pinned =
      evaluator.addObject("world_box", gc::makeBox(Eigen::Vector3d(0.05, 0.05, 0.05)));
  for (int i = 0; i < 40; ++i) {
    const double scale = 1.0 + 0.01 * i;
    const auto object = evaluator.loadObject(box, scale);
    ASSERT_TRUE(object);
    EXPECT_LE(evaluator.cachedBytes(), config.cache_bytes + pinned->bytes) << i;
  }
  EXPECT_LE(evaluator.cachedObjects(), 4u);
  EXPECT_EQ(evaluator.findObject("world_box"), pinned);  // never evicted
  // The most recent scales are still there: loading one again returns the cached object.
  const auto recent = evaluator.loadObject(box, 1.39);
  EXPECT_EQ(evaluator.loadObject(box, 1.39), recent);

  // A budget of 0 keeps nothing beyond the call that loaded it.
  config.cache_bytes = 0;
  ge::GraspEvaluator none(panda_, config);
  EXPECT_TRUE(none.loadObject(box, 1.0));
  EXPECT_EQ(none.cachedObjects(), 0u);
}
