// Scene builder and SimWorld (ROS-free): the VGN / GIGA scene types come out physically sensible
// (resting, inside the workspace, not interpenetrating), reproducible from their seed, and the
// depth camera sees them where they are.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <btBulletDynamicsCommon.h>
#include <LinearMath/btConvexHullComputer.h>

#include "graspldm_ros/core/mesh_primitives.h"
#include "graspldm_ros/sim/scene_builder.h"
#include "graspldm_ros/sim/sim_world.h"
#include "../support/temp_dir.h"

namespace graspldm_ros::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRestTolerance = 0.002;         // m: "on the table" / "on another object"
constexpr double kPenetrationTolerance = 0.003;  // m: allowed overlap between objects

// ---- helpers ----------------------------------------------------------------------------------

Eigen::Matrix3Xd worldVertices(const SimWorld& world, const std::string& name) {
  return world.objectPose(name) * world.object(name).mesh->vertices();
}

/// Smallest signed distance between two objects' Bullet shapes (hull pieces), reported up to
/// `threshold` apart; +inf when farther.
double bulletDistance(SimWorld& world, const std::string& a, const std::string& b,
                      double threshold = 0.01) {
  struct Callback : btCollisionWorld::ContactResultCallback {
    double min_distance = std::numeric_limits<double>::infinity();
    btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper*, int, int,
                             const btCollisionObjectWrapper*, int, int) override {
      min_distance = std::min(min_distance, static_cast<double>(cp.getDistance()));
      return 0;
    }
  } callback;
  callback.m_closestDistanceThreshold = static_cast<btScalar>(threshold);
  world.dynamicsWorld().contactPairTest(world.body(a), world.body(b), callback);
  return callback.min_distance;
}

/// Outward planes (n, d) with n·x + d ≤ 0 inside, of the convex hull of a point set.
std::vector<Eigen::Vector4d> hullPlanes(const Eigen::Matrix3Xd& points) {
  btConvexHullComputer computer;
  computer.compute(points.data(), static_cast<int>(3 * sizeof(double)),
                   static_cast<int>(points.cols()), 0, 0);
  std::vector<Eigen::Vector4d> planes;
  const Eigen::Vector3d centre = points.rowwise().mean();
  for (int f = 0; f < computer.faces.size(); ++f) {
    const btConvexHullComputer::Edge* e = &computer.edges[computer.faces[f]];
    const btVector3& p0 = computer.vertices[e->getSourceVertex()];
    const btVector3& p1 = computer.vertices[e->getNextEdgeOfFace()->getSourceVertex()];
    const btVector3& p2 =
        computer.vertices[e->getNextEdgeOfFace()->getNextEdgeOfFace()->getSourceVertex()];
    const Eigen::Vector3d a(p0.x(), p0.y(), p0.z()), b(p1.x(), p1.y(), p1.z()),
        c(p2.x(), p2.y(), p2.z());
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-12) continue;
    n.normalize();
    if (n.dot(centre - a) > 0) n = -n;
    planes.emplace_back(n.x(), n.y(), n.z(), -n.dot(a));
  }
  return planes;
}

/// How deep (m) the deepest vertex of `a` lies inside any hull piece of `b` (0 if none inside).
/// Independent of Bullet's contact generation: plain plane tests on the pieces' hulls.
double vertexPenetration(const SimWorld& world, const std::string& a, const std::string& b) {
  const Eigen::Matrix3Xd va = worldVertices(world, a);
  const Eigen::Isometry3d pose_b = world.objectPose(b);
  double deepest = 0.0;
  for (const Eigen::Matrix3Xd& piece : world.object(b).geometry->hulls) {
    const std::vector<Eigen::Vector4d> planes = hullPlanes(pose_b * piece);
    for (Eigen::Index i = 0; i < va.cols(); ++i) {
      double depth = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector4d& p : planes) {
        depth = std::min(depth, -(p.head<3>().dot(va.col(i)) + p.w()));
      }
      deepest = std::max(deepest, depth);
    }
  }
  return deepest;
}

/// The physical checks every built scene must pass.
void expectPlausibleScene(SimWorld& world, const SceneReport& report, double footprint_slack) {
  SCOPED_TRACE(report.summary());
  const Workspace& ws = world.workspace();
  const std::vector<std::string> names = world.objectNames();
  EXPECT_EQ(names, report.object_names);
  EXPECT_TRUE(report.settled);
  EXPECT_EQ(static_cast<int>(names.size() + report.removed.size()) + report.placement_failures,
            report.requested);
  EXPECT_TRUE(world.atRest(0.01, 0.2));

  for (const std::string& name : names) {
    SCOPED_TRACE(name + " (" + world.object(name).type + ")");
    const Eigen::Matrix3Xd v = worldVertices(world, name);
    const Eigen::Vector3d com = world.objectPose(name) * world.object(name).geometry->com;
    // Inside the workspace: centre of mass (VGN's criterion) and the whole footprint.
    EXPECT_TRUE(ws.contains(com)) << com.transpose();
    EXPECT_GE(v.row(0).minCoeff(), ws.origin.x() - footprint_slack);
    EXPECT_GE(v.row(1).minCoeff(), ws.origin.y() - footprint_slack);
    EXPECT_LE(v.row(0).maxCoeff(), ws.origin.x() + ws.size + footprint_slack);
    EXPECT_LE(v.row(1).maxCoeff(), ws.origin.y() + ws.size + footprint_slack);
    // Not sunk into the table (the sphere's hull is a 64-point inner approximation: < 1 mm).
    const double min_z = v.row(2).minCoeff();
    EXPECT_GE(min_z, -kRestTolerance);
    // Resting: on the table, or on another object.
    bool supported = min_z <= kRestTolerance;
    for (const std::string& other : names) {
      if (other == name || supported) continue;
      supported = bulletDistance(world, name, other) <= kRestTolerance;
    }
    EXPECT_TRUE(supported) << "lowest vertex at z = " << min_z << " and touching no object";
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (std::size_t j = i + 1; j < names.size(); ++j) {
      SCOPED_TRACE(names[i] + " / " + names[j]);
      EXPECT_GE(bulletDistance(world, names[i], names[j]), -kPenetrationTolerance);
      EXPECT_LE(vertexPenetration(world, names[i], names[j]), kPenetrationTolerance);
      EXPECT_LE(vertexPenetration(world, names[j], names[i]), kPenetrationTolerance);
    }
  }
}

std::vector<Eigen::Matrix4d> poseMatrices(const SimWorld& world) {
  std::vector<Eigen::Matrix4d> out;
  for (const ObjectPose& p : world.objectPoses()) out.push_back(p.pose.matrix());
  return out;
}

bool bitwiseEqual(const std::vector<Eigen::Matrix4d>& a, const std::vector<Eigen::Matrix4d>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::memcmp(a[i].data(), b[i].data(), sizeof(double) * 16) != 0) return false;
  }
  return true;
}

/// The expected depth at pixel (u, v): where its viewing ray meets the plane through `point`
/// with normal `normal` (world frame).
double rayPlaneDepth(const Eigen::Isometry3d& camera_from_world, const CameraIntrinsics& k, int u,
                     int v, const Eigen::Vector3d& point, const Eigen::Vector3d& normal) {
  const Eigen::Isometry3d world_from_camera = camera_from_world.inverse();
  const Eigen::Vector3d origin = world_from_camera.translation();
  const Eigen::Vector3d dir = world_from_camera.linear() * pixelRay(k, u, v);  // z_cam = 1 per unit
  const double t = normal.dot(point - origin) / normal.dot(dir);
  return t;  // dir has optical-axis component 1, so the ray parameter is the depth
}

std::set<int> maskIds(const cv::Mat& mask) {
  std::set<int> ids;
  for (int r = 0; r < mask.rows; ++r) {
    for (int c = 0; c < mask.cols; ++c) ids.insert(mask.at<std::int32_t>(r, c));
  }
  return ids;
}

// ---- scene types and input checks -------------------------------------------------------------

TEST(SceneTypes, NamesRoundTripAndUnknownNamesListTheValidOnes) {
  for (const std::string& name : sceneTypeNames()) EXPECT_EQ(toString(parseSceneType(name)), name);
  try {
    parseSceneType("heap");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown scene type 'heap'"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("single, packed, pile"), std::string::npos) << e.what();
  }
}

TEST(SceneBuilder, BadInputThrowsClearlyAndLeavesTheWorldAlone) {
  SimWorld world;
  world.reset(SceneType::kSingle, 0, 1);
  ASSERT_EQ(world.numObjects(), 1u);
  for (int count : {0, -1, 21}) {
    try {
      world.reset(SceneType::kPacked, 0, count);
      FAIL() << "count " << count << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(
          std::string(e.what()).find("count must be in [1, 20], got " + std::to_string(count)),
          std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW(world.reset("Packed", 0, 5), std::invalid_argument);
  EXPECT_EQ(world.objectNames(), std::vector<std::string>{"object_1"});

  EXPECT_THROW(buildScene(world, SceneType::kPacked, 0, 5, {}), std::invalid_argument);
  SceneOptions bad;
  bad.max_placement_tries = 0;
  EXPECT_THROW(buildScene(world, SceneType::kPacked, 0, 5, world.objectSet(), bad),
               std::invalid_argument);
  EXPECT_EQ(world.numObjects(), 1u);
}

TEST(SceneBuilder, BuiltinObjectsAreClosedAndGraspableByThePanda) {
  const std::vector<ObjectSpec> set = makeObjectSet();
  ASSERT_EQ(set.size(), builtinPrimitives().size());
  for (const ObjectSpec& spec : set) {
    SCOPED_TRACE(spec.type);
    EXPECT_TRUE(spec.mesh->check().closed);
    const Eigen::Vector3d extent = spec.mesh->boundingBox().sizes();
    EXPECT_LE(std::min(extent.x(), extent.y()), 0.07 + 1e-9);  // fits the 8 cm opening
    EXPECT_GE(extent.minCoeff(), 0.02);
    EXPECT_LE(extent.maxCoeff(), 0.12 + 1e-9);
  }
}

// ---- scenes ---------------------------------------------------------------------------------

TEST(SceneBuilder, SingleObjectRestsUprightNearTheCentre) {
  SimWorld world;
  for (std::uint32_t seed : {0u, 1u, 2u}) {
    const SceneReport report = world.reset(SceneType::kSingle, seed, 5);  // count ignored
    ASSERT_EQ(report.object_names, std::vector<std::string>{"object_1"});
    expectPlausibleScene(world, report, 0.0);
    const Eigen::Isometry3d pose = world.objectPose("object_1");
    const Eigen::Vector3d com = pose * world.object("object_1").geometry->com;
    EXPECT_LE(std::abs(com.x() - 0.15), 0.02 + 1e-3);
    EXPECT_LE(std::abs(com.y() - 0.15), 0.02 + 1e-3);
    EXPECT_GT(pose.linear().col(2).z(), std::cos(2.0 * kPi / 180.0));  // still upright
  }
}

TEST(SceneBuilder, PackedScenesRestUprightInTheInnerWorkspaceWithoutOverlap) {
  SimWorld world;
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const SceneReport report = world.reset(SceneType::kPacked, seed, 5);
    EXPECT_EQ(report.object_names.size(), 5u) << report.summary();
    expectPlausibleScene(world, report, 0.0);
    for (const ObjectPose& p : world.objectPoses()) {
      EXPECT_GT(p.pose.linear().col(2).z(), std::cos(5.0 * kPi / 180.0)) << p.name;
      const Eigen::Vector3d com = p.pose * world.object(p.name).geometry->com;
      EXPECT_GE(com.x(), 0.08 - 2e-3);
      EXPECT_LE(com.x(), 0.22 + 2e-3);
      EXPECT_GE(com.y(), 0.08 - 2e-3);
      EXPECT_LE(com.y(), 0.22 + 2e-3);
    }
  }
}

TEST(SceneBuilder, PileScenesRestInsideTheWorkspaceWithoutOverlap) {
  SimWorld world;
  bool stacked = false;  // at least one object resting on another somewhere
  for (std::uint32_t seed : {0u, 1u, 2u, 3u}) {
    const SceneReport report = world.reset(SceneType::kPile, seed, 5);
    EXPECT_GE(report.object_names.size(), 4u) << report.summary();
    // Objects leaning on a wall may tip outwards a little when the walls go.
    expectPlausibleScene(world, report, 0.03);
    for (const std::string& name : report.object_names) {
      stacked = stacked || worldVertices(world, name).row(2).minCoeff() > 0.01;
    }
  }
  EXPECT_TRUE(stacked) << "no object ended on top of another in four piles";
}

TEST(SceneBuilder, SettledScenesStayPutWhileTheWorldKeepsStepping) {
  // The node steps the world forever: resting objects must not creep (tf would drift).
  SimWorld world;
  for (SceneType type : {SceneType::kPacked, SceneType::kPile}) {
    world.reset(type, 0, 5);
    const std::vector<ObjectPose> before = world.objectPoses();
    world.step(10.0);
    const std::vector<ObjectPose> after = world.objectPoses();
    ASSERT_EQ(before.size(), after.size());
    for (std::size_t i = 0; i < before.size(); ++i) {
      EXPECT_LT((after[i].pose.translation() - before[i].pose.translation()).norm(), 0.005)
          << toString(type) << " " << before[i].name;
    }
  }
}

TEST(SceneBuilder, SameSeedGivesBitIdenticalScenesAndOtherSeedsDiffer) {
  for (SceneType type : {SceneType::kSingle, SceneType::kPacked, SceneType::kPile}) {
    SCOPED_TRACE(toString(type));
    SimWorld a;
    SimWorld b;
    a.reset(type, 7, 5);
    b.reset(SceneType::kPile, 99, 3);  // a different history must not matter
    b.reset(type, 7, 5);
    EXPECT_TRUE(bitwiseEqual(poseMatrices(a), poseMatrices(b)));
    const std::vector<Eigen::Matrix4d> first = poseMatrices(a);
    a.reset(type, 7, 5);
    EXPECT_TRUE(bitwiseEqual(first, poseMatrices(a)));
    a.reset(type, 8, 5);
    EXPECT_FALSE(bitwiseEqual(first, poseMatrices(a)));
  }
}

TEST(SceneBuilder, ObjectsFromMeshFiles) {
  // A box written to an OBJ file and the shared ACRONYM mug (HACD pieces: it is not convex).
  test_support::TempDir dir;
  core::makeBox(Eigen::Vector3d(0.02, 0.03, 0.04)).save(dir.file("crate.obj"));
  std::vector<ObjectSpec> set = {ObjectSpec::fromFile(dir.file("crate.obj"))};
  EXPECT_EQ(set[0].type, "crate");
#ifdef GRASPLDM_SHARED_DIR
  const std::string mug = std::string(GRASPLDM_SHARED_DIR) +
                          "/data/acronym/meshes/Mug/10f6e09036350e92b3f21f1137c3c347.obj";
  set.push_back(ObjectSpec::fromFile(mug, 0.0002682457830986903, "mug"));
#endif
  SimWorldOptions options;
  options.object_set = set;
  SimWorld world(options);
  const SceneReport report = world.reset(SceneType::kPacked, 4, 3);
  EXPECT_GE(report.object_names.size(), 2u) << report.summary();
  expectPlausibleScene(world, report, 0.0);
}

TEST(SceneBuilder, BuiltinSetStandsUprightAsBefore) {
  // Every built-in primitive is stable upright, so resting-pose placement (auto) must give the
  // scenes of always-upright placement bit for bit: the same draws, the same poses.
  std::vector<ObjectSpec> always_upright = makeObjectSet();
  for (ObjectSpec& spec : always_upright) spec.resting = RestingMode::kUpright;
  SimWorldOptions options;
  options.object_set = always_upright;
  SimWorld reference(options);
  SimWorld world;
  for (const SceneType type : {SceneType::kSingle, SceneType::kPacked}) {
    for (const std::uint32_t seed : {0u, 3u}) {
      SCOPED_TRACE(toString(type) + " " + std::to_string(seed));
      world.reset(type, seed, 5);
      reference.reset(type, seed, 5);
      EXPECT_TRUE(bitwiseEqual(poseMatrices(world), poseMatrices(reference)));
    }
  }
}

/// True when one of the mesh-frame directions `normals` points down (within `degrees`) in `pose`.
bool liesOnOneOf(const Eigen::Isometry3d& pose, const std::vector<Eigen::Vector3d>& normals,
                 double degrees) {
  for (const Eigen::Vector3d& n : normals) {
    if ((pose.linear() * n).dot(-Eigen::Vector3d::UnitZ()) > std::cos(degrees * kPi / 180.0)) {
      return true;
    }
  }
  return false;
}

TEST(SceneBuilder, MeshThatCannotStandUprightIsSetDownOnAFace) {
  // A box stored tilted by 40 degrees: upright it would topple, so packed scenes put it down on
  // one of its faces (drawn by probability), where it stays.
  const Eigen::Isometry3d tilt(Eigen::AngleAxisd(40.0 * kPi / 180.0, Eigen::Vector3d::UnitX()));
  test_support::TempDir dir;
  core::makeBox(Eigen::Vector3d(0.02, 0.025, 0.035)).transformed(tilt).save(dir.file("tilted.obj"));
  std::vector<Eigen::Vector3d> normals;
  for (int axis = 0; axis < 3; ++axis) {
    normals.push_back(tilt.linear().col(axis));
    normals.push_back(-tilt.linear().col(axis));
  }
  SimWorldOptions options;
  options.object_set = {ObjectSpec::fromFile(dir.file("tilted.obj"))};
  SimWorld world(options);
  std::set<int> faces_down;
  for (const std::uint32_t seed : {1u, 2u, 3u}) {
    const SceneReport report = world.reset(SceneType::kPacked, seed, 3);
    expectPlausibleScene(world, report, 0.0);
    for (const ObjectPose& p : world.objectPoses()) {
      EXPECT_TRUE(liesOnOneOf(p.pose, normals, 1.0)) << p.name;
      for (std::size_t i = 0; i < normals.size(); ++i) {
        if (liesOnOneOf(p.pose, {normals[i]}, 1.0)) faces_down.insert(static_cast<int>(i));
      }
    }
  }
  EXPECT_GE(faces_down.size(), 2u) << "nine placements, always the same face";

  // Where they were put down, before settling (one step): on a face already, whereas the
  // mesh's own upright stands 40 degrees off any face.
  SceneOptions one_step;
  one_step.settle_timeout = world.options().time_step;
  for (const RestingMode mode : {RestingMode::kAuto, RestingMode::kUpright}) {
    std::vector<ObjectSpec> set = options.object_set;
    set[0].resting = mode;
    buildScene(world, SceneType::kPacked, 4, 3, set, one_step);
    for (const ObjectPose& p : world.objectPoses()) {
      EXPECT_EQ(liesOnOneOf(p.pose, normals, 1.0), mode == RestingMode::kAuto) << p.name;
    }
  }
}

TEST(SceneBuilder, RestingAnyDrawsOtherFacesThanUpright) {
  std::vector<ObjectSpec> set =
      makeObjectSet({{"box_tall", PrimitiveObject::Shape::kBox, {0.04, 0.06, 0.10}}});
  set[0].resting = RestingMode::kAny;
  SimWorldOptions options;
  options.object_set = set;
  SimWorld world(options);
  int lying = 0, total = 0;
  for (const std::uint32_t seed : {1u, 2u, 3u}) {
    const SceneReport report = world.reset(SceneType::kPacked, seed, 3);
    expectPlausibleScene(world, report, 0.0);
    for (const ObjectPose& p : world.objectPoses()) {
      ++total;
      lying += std::abs(p.pose.linear()(2, 2)) < 0.5;  // its long axis is not vertical
    }
  }
  EXPECT_GT(lying, 0) << total << " placements";
}

// ---- SimWorld -------------------------------------------------------------------------------

TEST(SimWorld, RemoveObjectAndUnknownNames) {
  SimWorld world;
  world.reset(SceneType::kPile, 2, 5);
  ASSERT_EQ(world.numObjects(), 5u);
  // Remove the lowest object: whatever rested on it falls and settles again.
  std::string lowest;
  double lowest_z = std::numeric_limits<double>::infinity();
  for (const ObjectPose& p : world.objectPoses()) {
    const double z = (p.pose * world.object(p.name).geometry->com).z();
    if (z < lowest_z) lowest_z = z, lowest = p.name;
  }
  world.removeObject(lowest);
  EXPECT_EQ(world.numObjects(), 4u);
  EXPECT_FALSE(world.hasObject(lowest));
  EXPECT_EQ(world.body(lowest), nullptr);
  for (const ObjectPose& p : world.objectPoses()) EXPECT_NE(p.name, lowest);
  world.step(2.0);
  for (const std::string& name : world.objectNames()) {
    EXPECT_GE(worldVertices(world, name).row(2).minCoeff(), -kRestTolerance) << name;
  }

  try {
    world.removeObject(lowest);
    FAIL() << "removed twice";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("unknown object '" + lowest + "'"), std::string::npos) << what;
    EXPECT_NE(what.find(world.objectNames().front()), std::string::npos) << what;
  }
  EXPECT_THROW(world.objectPose("table"), std::invalid_argument);
}

TEST(SimWorld, StepCarriesTheRemainderAndHooksSeeTheBodies) {
  SimWorld world;
  world.reset(SceneType::kSingle, 0, 1);
  world.clear();
  EXPECT_EQ(world.numObjects(), 0u);
  EXPECT_EQ(world.simTime(), 0.0);
  int steps = 0;
  for (int i = 0; i < 240; ++i) steps += world.step(1.0 / 240.0);
  EXPECT_EQ(steps, 240);
  steps = 0;
  for (int i = 0; i < 10; ++i) steps += world.step(0.1 / 240.0);
  EXPECT_EQ(steps, 1);
  EXPECT_THROW(world.step(-1.0), std::invalid_argument);
  EXPECT_THROW(world.step(std::nan("")), std::invalid_argument);

  // An object dropped from 5 cm lands on the table; the hooks map its body back to it.
  const std::uint64_t generation = world.generation();
  const std::string name = world.addObject(
      world.objectSet().front(), Eigen::Isometry3d(Eigen::Translation3d(0.15, 0.15, 0.1)));
  EXPECT_EQ(name, "object_1");
  btRigidBody* body = world.body(name);
  ASSERT_NE(body, nullptr);
  EXPECT_EQ(SimWorld::objectIdOf(body), 1);
  EXPECT_EQ(SimWorld::objectIdOf(world.tableBody()), 0);
  EXPECT_EQ(world.dynamicsWorld().getNumCollisionObjects(), 2);
  world.step(1.0);
  EXPECT_NEAR(worldVertices(world, name).row(2).minCoeff(), 0.0, kRestTolerance);
  EXPECT_EQ(world.generation(), generation);
  world.clear();
  EXPECT_NE(world.generation(), generation);
}

TEST(SimWorld, RenderedDepthMatchesTheBoxTopAndTheMaskItsId) {
  // One box so the top face is a known plane.
  ObjectSpec box;
  box.type = "box";
  box.mesh = std::make_shared<const core::Mesh>(core::makeBox(Eigen::Vector3d(0.03, 0.025, 0.04)));
  SimWorldOptions options;
  options.object_set = {box};
  SimWorld world(options);
  world.reset(SceneType::kSingle, 5, 1);

  const CameraIntrinsics k;  // 640 × 480, f = 540
  const Eigen::Isometry3d camera_from_world = SphereViewpoint::gigaSideView().cameraFromWorld();
  cv::Mat depth, mask;
  world.renderDepth(camera_from_world, k, depth, &mask);
  ASSERT_EQ(depth.type(), CV_32FC1);
  ASSERT_EQ(mask.type(), CV_32SC1);

  const Eigen::Isometry3d pose = world.objectPose("object_1");
  const Eigen::Vector3d top = pose * Eigen::Vector3d(0, 0, 0.04);
  const Eigen::Vector3d normal = pose.linear().col(2);
  const Eigen::Vector2d uv = project(k, camera_from_world * top);
  const int u = static_cast<int>(std::lround(uv.x()));
  const int v = static_cast<int>(std::lround(uv.y()));
  ASSERT_TRUE(u >= 0 && u < k.width && v >= 0 && v < k.height);
  EXPECT_EQ(mask.at<std::int32_t>(v, u), 1);
  // Projected distance of the top centre (within the half-pixel rounding along the 30° slope)...
  EXPECT_NEAR(depth.at<float>(v, u), (camera_from_world * top).z(), 2e-3);
  // ...and exactly where that pixel's ray meets the top face.
  EXPECT_NEAR(depth.at<float>(v, u), rayPlaneDepth(camera_from_world, k, u, v, top, normal), 1e-5);

  // The table in front of it: background id 0 and the depth of the z = 0 plane.
  const Eigen::Vector2d far_uv = project(k, camera_from_world * Eigen::Vector3d(0.15, 0.02, 0.0));
  const int fu = static_cast<int>(std::lround(far_uv.x()));
  const int fv = static_cast<int>(std::lround(far_uv.y()));
  EXPECT_EQ(mask.at<std::int32_t>(fv, fu), 0);
  EXPECT_NEAR(depth.at<float>(fv, fu),
              rayPlaneDepth(camera_from_world, k, fu, fv, Eigen::Vector3d::Zero(),
                            Eigen::Vector3d::UnitZ()),
              1e-5);

  // After removal the box disappears from both images.
  world.removeObject("object_1");
  world.renderDepth(camera_from_world, k, depth, &mask);
  EXPECT_EQ(maskIds(mask), std::set<int>{0});
}

TEST(SimWorld, InstanceMaskShowsEveryVisibleObject) {
  SimWorld world;
  world.reset(SceneType::kPile, 1, 5);
  const CameraIntrinsics k;
  const Eigen::Isometry3d camera_from_world = SphereViewpoint::gigaSideView().cameraFromWorld();
  cv::Mat depth, mask;
  world.renderDepth(camera_from_world, k, depth, &mask);

  std::set<int> valid = {0};
  for (const ObjectPose& p : world.objectPoses()) valid.insert(p.id);
  const std::set<int> seen = maskIds(mask);
  for (int id : seen) EXPECT_EQ(valid.count(id), 1u) << "mask id " << id << " is no object";

  // An object is visible where, rendered alone on the table, it lies in front of everything the
  // full scene shows there. Every such object must be in the mask, exactly on those pixels.
  DepthRenderer renderer(k, world.options().render);
  const SceneMesh table = makePlane(0);
  int visible = 0;
  for (const ObjectPose& p : world.objectPoses()) {
    SCOPED_TRACE(p.name);
    const SimObject& info = world.object(p.name);
    const std::vector<SceneMesh> alone = {
        table, {p.id, p.pose, info.mesh->vertices(), info.mesh->triangles()}};
    cv::Mat depth_alone, mask_alone;
    renderer.render(alone, camera_from_world, depth_alone, &mask_alone);
    int unoccluded = 0, mismatched = 0;
    for (int r = 0; r < k.height; ++r) {
      for (int c = 0; c < k.width; ++c) {
        const bool mine = mask_alone.at<std::int32_t>(r, c) == p.id;
        if (mask.at<std::int32_t>(r, c) == p.id) {
          // Where the full mask says "this object", the depth is this object's surface.
          if (!mine || std::abs(depth.at<float>(r, c) - depth_alone.at<float>(r, c)) > 1e-6f)
            ++mismatched;
          ++unoccluded;
        } else if (mine && depth.at<float>(r, c) > depth_alone.at<float>(r, c) + 1e-6f) {
          ++mismatched;  // nothing nearer there, yet the mask does not show it
        }
      }
    }
    EXPECT_EQ(mismatched, 0);
    if (unoccluded > 0) {
      ++visible;
      EXPECT_EQ(seen.count(p.id), 1u);
    }
  }
  EXPECT_GE(visible, 4);  // a 30° side view of a 5-object pile hides at most one
}

}  // namespace
}  // namespace graspldm_ros::sim
