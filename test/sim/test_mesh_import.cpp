// Mesh files as object sets load them (sim::ObjectSpec::fromFile): broken files written by the
// test are repaired with one note naming the file, unusable ones are errors naming it, and the
// shared YCB dev meshes load unchanged with their resting poses.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "graspldm_ros/core/mesh_primitives.h"
#include "graspldm_ros/core/mesh_repair.h"
#include "graspldm_ros/sim/object_set.h"
#include "graspldm_ros/sim/resting_poses.h"
#include "graspldm_ros/sim/scene_builder.h"
#include "../support/temp_dir.h"

namespace graspldm_ros::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// The box without its two +z triangles (a 4-edge hole), as an exporter that lost a face.
core::Mesh openBox() {
  const core::Mesh box = core::makeBox(Eigen::Vector3d(0.02, 0.03, 0.04));
  Eigen::Matrix3Xi t(3, 10);
  int k = 0;
  for (Eigen::Index f = 0; f < 12; ++f) {
    double z = 0.0;
    for (int j = 0; j < 3; ++j) z += box.vertices()(2, box.triangles()(j, f)) / 3.0;
    if (z < 0.04 - 1e-9) t.col(k++) = box.triangles().col(f);
  }
  return core::Mesh::fromArrays(box.vertices(), t);
}

TEST(MeshImport, OpenFileIsClosedWithOneNote) {
  test_support::TempDir dir;
  openBox().save(dir.file("crate.obj"));
  const ObjectSpec spec = ObjectSpec::fromFile(dir.file("crate.obj"));
  EXPECT_EQ(spec.note, "crate.obj: filled 1 hole (4 edges): closed now");
  ASSERT_TRUE(spec.mesh->check().closed);
  EXPECT_NEAR(spec.mesh->volume(), 0.04 * 0.06 * 0.08, 1e-6 * 0.04 * 0.06 * 0.08);
}

TEST(MeshImport, ClosedFileLoadsAsItIsWithoutNote) {
  test_support::TempDir dir;
  const core::Mesh can = core::makeCylinder(0.03, 0.09, 24);
  can.save(dir.file("can.obj"));
  const ObjectSpec spec = ObjectSpec::fromFile(dir.file("can.obj"));
  EXPECT_EQ(spec.note, "");
  const core::Mesh loaded = core::Mesh::load(dir.file("can.obj"));
  EXPECT_EQ(spec.mesh->vertices(), loaded.vertices());
  EXPECT_EQ(spec.mesh->triangles(), loaded.triangles());
}

TEST(MeshImport, MillimetreFileIsRescaledOnlyWithTheDefaultScale) {
  test_support::TempDir dir;
  core::makeCylinder(30.0, 90.0, 24).save(dir.file("can_mm.obj"));
  const ObjectSpec guessed = ObjectSpec::fromFile(dir.file("can_mm.obj"));
  EXPECT_NE(guessed.note.find("can_mm.obj: rescaled by 0.001"), std::string::npos) << guessed.note;
  EXPECT_NEAR(guessed.mesh->boundingBox().sizes().z(), 0.09, 1e-9);
  const ObjectSpec given = ObjectSpec::fromFile(dir.file("can_mm.obj"), 0.001);
  EXPECT_EQ(given.note, "");
  EXPECT_NEAR(given.mesh->boundingBox().sizes().z(), 0.09, 1e-9);
}

TEST(MeshImport, FileThatStaysOpenSaysWhereItsMassComesFrom) {
  // Two triangles missing that share one vertex: the holes meet there, the boundary is no
  // simple loop, and the fan fill leaves it alone.
  test_support::TempDir dir;
  const core::Mesh ball = core::makeIcosphere(0.03, 1);
  const Eigen::Matrix3Xi& t = ball.triangles();
  Eigen::Index other = -1;
  for (Eigen::Index f = 1; f < t.cols() && other < 0; ++f) {
    int shared = 0;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) shared += t(i, 0) == t(j, f);
    }
    if (shared == 1) other = f;
  }
  ASSERT_GT(other, 0);
  Eigen::Matrix3Xi kept(3, t.cols() - 2);
  int n = 0;
  for (Eigen::Index f = 0; f < t.cols(); ++f) {
    if (f != 0 && f != other) kept.col(n++) = t.col(f);
  }
  core::Mesh::fromArrays(ball.vertices(), kept).save(dir.file("pierced.obj"));
  const ObjectSpec spec = ObjectSpec::fromFile(dir.file("pierced.obj"));
  EXPECT_EQ(spec.note, "pierced.obj: open (6 boundary edges): mass from its convex hull");
  EXPECT_FALSE(spec.mesh->check().closed);
}

TEST(MeshImport, UnusableFileIsAnErrorNamingIt) {
  test_support::TempDir dir;
  {
    std::ofstream out(dir.file("line.obj"));
    out << "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n";
  }
  try {
    ObjectSpec::fromFile(dir.file("line.obj"));
    FAIL() << "loaded a mesh without area";
  } catch (const core::MeshError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("line.obj' is unusable: every triangle is degenerate"), std::string::npos)
        << what;
  }
}

TEST(MeshImport, ObjectSetRestingKey) {
  test_support::TempDir dir;
  core::makeBox(Eigen::Vector3d::Constant(0.02)).save(dir.file("cube.obj"));
  {
    std::ofstream out(dir.file("set.yaml"));
    out << "objects:\n  - {path: cube.obj, resting: any}\n  - cube.obj\n"
        << "  - {primitives: builtin, resting: upright}\n";
  }
  const std::vector<ObjectSpec> set = loadObjectSetFile(dir.file("set.yaml"));
  ASSERT_EQ(set.size(), 2 + builtinPrimitives().size());
  EXPECT_EQ(set[0].resting, RestingMode::kAny);
  EXPECT_EQ(set[1].resting, RestingMode::kAuto);
  for (std::size_t i = 2; i < set.size(); ++i) EXPECT_EQ(set[i].resting, RestingMode::kUpright);
  {
    std::ofstream out(dir.file("bad.yaml"));
    out << "objects:\n  - {path: cube.obj, resting: sideways}\n";
  }
  try {
    loadObjectSetFile(dir.file("bad.yaml"));
    FAIL() << "accepted resting: sideways";
  } catch (const ObjectSetError& e) {
    EXPECT_NE(std::string(e.what()).find("must be auto, upright or any, got 'sideways'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(parseRestingMode("any"), RestingMode::kAny);
  EXPECT_THROW(parseRestingMode("Any"), std::invalid_argument);
}

/// The shared YCB dev meshes: each loads as it is (closed, in metres: no note), is usable, and
/// rests upright as its file has it: the can and the bottle standing (within 1 degree), the
/// banana and the scissors lying on a side that the upright settles onto within 10 degrees.
TEST(MeshImport, YcbDevMeshes) {
  const std::string folder = std::string(GRASPLDM_SHARED_DIR) + "/data/ycb_dev";
  if (!std::filesystem::is_directory(folder)) GTEST_SKIP() << "shared data not found: " << folder;
  const struct {
    const char* name;
    double max_upright_tilt_degrees;
  } cases[] = {{"YcbBanana", 10.0},
               {"YcbMustardBottle", 1.0},
               {"YcbScissors", 10.0},
               {"YcbTomatoSoupCan", 1.0}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const ObjectSpec spec = ObjectSpec::fromFile(folder + "/" + c.name + ".obj");
    EXPECT_EQ(spec.note, "");
    ASSERT_TRUE(spec.mesh->check().closed);
    const RestingAnalysis a = restingPoses(*spec.mesh);
    std::string text;
    for (const auto& line : a.describe()) text += line + "\n";
    ASSERT_GE(a.poses.size(), 1u);
    double total = 0.0;
    for (const RestingPose& p : a.poses) total += p.probability;
    EXPECT_NEAR(total, 1.0, 1e-9);
    ASSERT_GE(a.upright, 0) << text;
    EXPECT_LE(a.upright_tilt, c.max_upright_tilt_degrees * kPi / 180.0) << text;
  }
}

/// A real scan broken the ways exports break it: in millimetres, every triangle with its own
/// vertices (copies a rounding error apart), every third triangle flipped, a speck of debris.
/// Loading gives the scan back, up to where the weld put each vertex (its first copy).
TEST(MeshImport, BrokenYcbCanIsRepairedToTheOriginal) {
  const std::string file = std::string(GRASPLDM_SHARED_DIR) + "/data/ycb_dev/YcbTomatoSoupCan.obj";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "shared data not found: " << file;
  const core::Mesh can = core::Mesh::load(file);
  const Eigen::Index n = can.triangles().cols();
  Eigen::Matrix3Xd v(3, 3 * n + 8);
  Eigen::Matrix3Xi t(3, n + 12);
  for (Eigen::Index f = 0; f < n; ++f) {
    for (int k = 0; k < 3; ++k) {
      // Copies up to 0.1 um apart (single-precision noise of an export), within the weld.
      v.col(3 * f + k) = 1000.0 * can.vertices().col(can.triangles()(k, f));
      v(0, 3 * f + k) += 5e-5 * static_cast<double>(f % 3);
      t(k, f) = static_cast<int>(3 * f + k);
    }
    if (f % 3 == 0) std::swap(t(1, f), t(2, f));
  }
  const core::Mesh speck = core::makeBox(Eigen::Vector3d::Constant(0.5));  // 1 mm, in mm
  v.rightCols(8) = speck.vertices().colwise() + Eigen::Vector3d(200.0, 0.0, 0.0);
  t.rightCols(12) = speck.triangles().array() + static_cast<int>(3 * n);
  test_support::TempDir dir;
  core::Mesh::fromArrays(v, t).save(dir.file("can.obj"));

  const ObjectSpec spec = ObjectSpec::fromFile(dir.file("can.obj"));
  EXPECT_EQ(spec.note.rfind("can.obj: rescaled by 0.001", 0), 0u) << spec.note;
  EXPECT_NE(spec.note.find("merged"), std::string::npos) << spec.note;
  EXPECT_NE(spec.note.find("dropped 1 small component"), std::string::npos) << spec.note;
  EXPECT_NE(spec.note.find("reoriented"), std::string::npos) << spec.note;
  EXPECT_NE(spec.note.find(": closed now"), std::string::npos) << spec.note;
  ASSERT_TRUE(spec.mesh->check().closed);
  EXPECT_EQ(spec.mesh->numVertices(), can.numVertices());
  EXPECT_EQ(spec.mesh->numTriangles(), can.numTriangles());
  const core::MassProperties repaired = spec.mesh->massProperties(1.0);
  const core::MassProperties original = can.massProperties(1.0);
  EXPECT_FALSE(repaired.flipped);
  EXPECT_NEAR(repaired.volume, original.volume, 1e-6 * original.volume);  // 2.9e-8
  EXPECT_LT((repaired.com - original.com).norm(), 1e-6);
}

}  // namespace
}  // namespace graspldm_ros::sim
