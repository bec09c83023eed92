// Unit tests for core::diagnose on meshes broken on purpose (written to a temp dir and loaded
// back, as a user's file would be) and on the real shared meshes: YCB dev objects and the
// ACRONYM mug, with what their diagnosis actually is.
#include "graspldm_ros/core/mesh_diagnosis.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "../support/acronym_example.h"
#include "../support/temp_dir.h"
#include "../support/mesh_edits.h"

#include "graspldm_ros/data/acronym_file.h"

namespace graspldm_ros::core {
namespace {

using graspldm_ros::test_support::TempDir;

/// Axis-aligned box [0,sx]×[0,sy]×[0,sz] shifted by `at`, triangles counter-clockwise seen
/// from outside (the same layout as test_mesh.cpp: triangles 2k, 2k+1 form one side).
Mesh box(double sx, double sy, double sz, const Eigen::Vector3d& at = Eigen::Vector3d::Zero()) {
  Eigen::Matrix3Xd v(3, 8);
  for (int i = 0; i < 8; ++i) {
    v.col(i) = at + Eigen::Vector3d(i & 1 ? sx : 0.0, i & 2 ? sy : 0.0, i & 4 ? sz : 0.0);
  }
  Eigen::Matrix3Xi t(3, 12);
  t << 0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1,  //
      2, 3, 5, 7, 1, 5, 7, 6, 4, 6, 3, 7,   //
      3, 1, 7, 6, 5, 4, 3, 7, 6, 2, 7, 5;
  return Mesh::fromArrays(v, t);
}

using test_support::unshared;

using test_support::concatenate;

Mesh withTriangles(const Mesh& mesh, const Eigen::Matrix3Xi& triangles) {
  return Mesh::fromArrays(mesh.vertices(), triangles);
}

/// Saves `mesh` as an OBJ in `dir` and loads it back, as diagnose sees a user's file.
Mesh roundTrip(const TempDir& dir, const std::string& name, const Mesh& mesh, double scale = 1) {
  mesh.save(dir.file(name));
  return Mesh::load(dir.file(name), scale);
}

std::string lines(const MeshDiagnosis& d) {
  std::string text;
  for (const auto& line : d.findings()) text += line + "\n";
  return text;
}

TEST(MeshDiagnosis, ClosedBoxIsOk) {
  TempDir dir;
  const MeshDiagnosis d = diagnose(roundTrip(dir, "box.obj", box(0.1, 0.2, 0.3)));
  EXPECT_EQ(d.verdict, MeshVerdict::kOk) << lines(d);
  EXPECT_EQ(d.num_vertices, 8u);
  EXPECT_EQ(d.num_triangles, 12u);
  EXPECT_EQ(d.duplicate_vertices, 0u);
  EXPECT_EQ(d.components, 1u);
  EXPECT_DOUBLE_EQ(d.largest_component_area_share, 1.0);
  EXPECT_TRUE(d.watertight);
  EXPECT_EQ(d.flipped_triangles, 0u);
  EXPECT_FALSE(d.inverted);
  EXPECT_NEAR(d.signed_volume, 0.006, 1e-9);
  EXPECT_NEAR(d.hull_volume, 0.006, 1e-9);
  EXPECT_TRUE(d.scale_warning.empty());
  EXPECT_EQ(d.findings().back().rfind("verdict: ok: ", 0), 0u) << lines(d);
}

TEST(MeshDiagnosis, OpenBoxIsPhysicsOnly) {
  TempDir dir;
  const Mesh closed = box(0.1, 0.2, 0.3);
  // Triangles 0 and 1 are the z = 0 side: a box without its bottom.
  const MeshDiagnosis d = diagnose(
      roundTrip(dir, "open.obj", withTriangles(closed, closed.triangles().rightCols(10).eval())));
  EXPECT_EQ(d.verdict, MeshVerdict::kPhysicsOnly) << lines(d);
  EXPECT_FALSE(d.watertight);
  EXPECT_EQ(d.boundary_edges, 4u);
  EXPECT_EQ(d.non_manifold_edges, 0u);
  EXPECT_EQ(d.components, 1u);
  EXPECT_EQ(d.flipped_triangles, 0u);
  EXPECT_FALSE(d.inverted);
  EXPECT_NEAR(d.hull_volume, 0.006, 1e-9);  // what physics would use for the mass
  EXPECT_NE(d.reason.find("convex hull"), std::string::npos) << d.reason;
}

TEST(MeshDiagnosis, ExactDuplicateVerticesAreMergedOnLoad) {
  TempDir dir;
  const Mesh split = unshared(box(0.1, 0.2, 0.3), 0.0);
  // In memory the 36 copies leave every edge open, but they would merge into a closed box.
  const MeshDiagnosis in_memory = diagnose(split);
  EXPECT_EQ(in_memory.duplicate_vertices, 28u);
  EXPECT_TRUE(in_memory.watertight) << lines(in_memory);
  EXPECT_EQ(in_memory.verdict, MeshVerdict::kRepairable);
  ASSERT_EQ(in_memory.repairs.size(), 1u);
  EXPECT_EQ(in_memory.repairs[0], "merge 28 duplicate vertices");
  EXPECT_FALSE(split.check().closed);
  // Mesh::load merges exactly equal positions itself.
  const MeshDiagnosis loaded = diagnose(roundTrip(dir, "split.obj", split));
  EXPECT_EQ(loaded.num_vertices, 8u);
  EXPECT_EQ(loaded.verdict, MeshVerdict::kOk) << lines(loaded);
}

TEST(MeshDiagnosis, NearDuplicateVerticesAreRepairable) {
  TempDir dir;
  // Copies 0.2 µm apart survive the single-precision load but lie within the weld tolerance.
  const Mesh loaded = roundTrip(dir, "near.obj", unshared(box(0.1, 0.2, 0.3), 2e-7));
  EXPECT_FALSE(loaded.check().closed);
  const MeshDiagnosis d = diagnose(loaded);
  EXPECT_GT(d.duplicate_vertices, 0u);
  EXPECT_EQ(d.duplicate_vertices + 8u, d.num_vertices);
  EXPECT_TRUE(d.watertight) << lines(d);
  EXPECT_EQ(d.verdict, MeshVerdict::kRepairable) << lines(d);
  EXPECT_NEAR(d.signed_volume, 0.006, 1e-6);
}

TEST(MeshDiagnosis, OneFlippedFaceIsRepairable) {
  TempDir dir;
  const Mesh closed = box(0.1, 0.2, 0.3);
  Eigen::Matrix3Xi t = closed.triangles();
  t.col(5).row(1).swap(t.col(5).row(2));
  const MeshDiagnosis d = diagnose(roundTrip(dir, "flipped.obj", withTriangles(closed, t)));
  EXPECT_TRUE(d.watertight);
  EXPECT_EQ(d.flipped_triangles, 1u);
  EXPECT_NEAR(d.flipped_share, 1.0 / 12.0, 1e-12);
  EXPECT_FALSE(d.inverted);
  EXPECT_NEAR(d.signed_volume, 0.006, 1e-9);
  EXPECT_EQ(d.verdict, MeshVerdict::kRepairable) << lines(d);
  ASSERT_EQ(d.repairs.size(), 1u);
  EXPECT_EQ(d.repairs[0], "reorient 1 flipped triangle");
}

TEST(MeshDiagnosis, InvertedBoxIsRepairable) {
  TempDir dir;
  const MeshDiagnosis d = diagnose(roundTrip(dir, "inverted.obj", box(0.1, 0.2, 0.3).flipped()));
  EXPECT_TRUE(d.watertight);
  EXPECT_EQ(d.flipped_triangles, 0u);  // consistent, just inwards
  EXPECT_TRUE(d.inverted);
  EXPECT_NEAR(d.signed_volume, -0.006, 1e-9);
  EXPECT_EQ(d.verdict, MeshVerdict::kRepairable) << lines(d);
  ASSERT_EQ(d.repairs.size(), 1u);
  EXPECT_EQ(d.repairs[0], "flip the inverted mesh");
  EXPECT_NE(lines(d).find("(negative: inverted)"), std::string::npos);
}

TEST(MeshDiagnosis, DegenerateTriangleIsRepairable) {
  const Mesh closed = box(0.1, 0.2, 0.3);
  Eigen::Matrix3Xi t(3, 13);
  t << closed.triangles(), Eigen::Vector3i(0, 1, 1);
  const MeshDiagnosis d = diagnose(withTriangles(closed, t));
  EXPECT_EQ(d.degenerate_triangles, 1u);
  EXPECT_TRUE(d.watertight);
  EXPECT_EQ(d.verdict, MeshVerdict::kRepairable);
  ASSERT_EQ(d.repairs.size(), 1u);
  EXPECT_EQ(d.repairs[0], "drop 1 degenerate triangle");
}

TEST(MeshDiagnosis, TwoDisjointBoxesAreTwoComponents) {
  TempDir dir;
  const Mesh two = concatenate(box(0.1, 0.1, 0.1), box(0.05, 0.05, 0.05, {0.3, 0.0, 0.0}));
  const MeshDiagnosis d = diagnose(roundTrip(dir, "two.obj", two));
  EXPECT_EQ(d.components, 2u);
  EXPECT_NEAR(d.largest_component_area_share, 0.06 / 0.075, 1e-6);  // single-precision load
  EXPECT_TRUE(d.watertight);
  EXPECT_NEAR(d.signed_volume, 0.001 + 0.000125, 1e-9);
  EXPECT_EQ(d.verdict, MeshVerdict::kOk) << lines(d);
}

TEST(MeshDiagnosis, MillimetresAreFlagged) {
  TempDir dir;
  const Mesh mm = box(100.0, 200.0, 300.0);
  const MeshDiagnosis d = diagnose(roundTrip(dir, "mm.obj", mm));
  EXPECT_NE(d.scale_warning.find("scale 0.001?"), std::string::npos) << d.scale_warning;
  EXPECT_NE(lines(d).find("scale 0.001?"), std::string::npos);
  EXPECT_EQ(d.verdict, MeshVerdict::kOk);  // the geometry itself is fine
  // Loaded with the right scale the warning goes away.
  const MeshDiagnosis scaled = diagnose(roundTrip(dir, "mm.obj", mm, 0.001));
  EXPECT_TRUE(scaled.scale_warning.empty()) << scaled.scale_warning;
  EXPECT_NEAR(scaled.extent.z(), 0.3, 1e-6);
  // Far too small: a 1 mm box.
  const MeshDiagnosis tiny = diagnose(box(0.001, 0.001, 0.001));
  EXPECT_NE(tiny.scale_warning.find("below 5 mm"), std::string::npos) << tiny.scale_warning;
}

TEST(MeshDiagnosis, EmptyMeshIsUnusable) {
  const MeshDiagnosis d = diagnose(Mesh());
  EXPECT_EQ(d.verdict, MeshVerdict::kUnusable);
  EXPECT_EQ(d.reason, "no triangles");
  EXPECT_STREQ(verdictName(d.verdict), "unusable");
}

TEST(MeshDiagnosis, EmptyAndGarbageFilesDoNotLoad) {
  TempDir dir;
  std::ofstream(dir.file("empty.obj")).flush();
  EXPECT_THROW(Mesh::load(dir.file("empty.obj")), MeshError);
  {
    std::ofstream garbage(dir.file("garbage.stl"), std::ios::binary);
    for (int i = 0; i < 200; ++i) garbage << static_cast<char>((i * 37) % 251);
  }
  try {
    Mesh::load(dir.file("garbage.stl"));
    FAIL() << "a garbage file loaded";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("garbage.stl"), std::string::npos) << e.what();
  }
}

/// The shared YCB dev meshes as they are: each is one closed, outward piece in metres (about
/// 15.7k triangles each, none duplicated, degenerate or flipped).
TEST(MeshDiagnosis, YcbDevMeshes) {
  for (const std::string name :
       {"YcbBanana", "YcbMustardBottle", "YcbScissors", "YcbTomatoSoupCan"}) {
    SCOPED_TRACE(name);
    const Mesh mesh =
        Mesh::load(std::string(GRASPLDM_SHARED_DIR) + "/data/ycb_dev/" + name + ".obj");
    const MeshDiagnosis d = diagnose(mesh);
    EXPECT_EQ(d.verdict, MeshVerdict::kOk) << lines(d);
    EXPECT_EQ(d.num_triangles, 15728u);
    EXPECT_EQ(d.duplicate_vertices, 0u);
    EXPECT_EQ(d.degenerate_triangles, 0u);
    EXPECT_EQ(d.components, 1u);
    EXPECT_TRUE(d.watertight);
    EXPECT_EQ(d.flipped_triangles, 0u);
    EXPECT_FALSE(d.inverted);
    EXPECT_NEAR(d.signed_volume, mesh.volume(), 1e-12);  // the same solid as massProperties
    EXPECT_GT(d.hull_volume, d.signed_volume);           // none of them is convex
    EXPECT_TRUE(d.scale_warning.empty()) << d.scale_warning;
    EXPECT_GT(d.extent.maxCoeff(), 0.09);
    EXPECT_LT(d.extent.maxCoeff(), 0.21);
  }
}

/// The ACRONYM mug at its file's scale: closed and outward, one piece, and far from convex
/// (its volume is under a fifth of its hull's), which is why it collides as a decomposition.
TEST(MeshDiagnosis, AcronymMug) {
  const data::AcronymGrasps file = data::readAcronym(test_support::kAcronymMugFile);
  const Mesh mesh = Mesh::load(file.object.meshPath(test_support::kAcronymDir), file.object.scale);
  const MeshDiagnosis d = diagnose(mesh);
  EXPECT_EQ(d.verdict, MeshVerdict::kOk) << lines(d);
  EXPECT_EQ(d.components, 1u);
  EXPECT_TRUE(d.watertight);
  EXPECT_EQ(d.flipped_triangles, 0u);
  EXPECT_NEAR(d.signed_volume, file.object.volume, 1e-3 * file.object.volume);
  EXPECT_LT(d.signed_volume, 0.2 * d.hull_volume);
  EXPECT_TRUE(d.scale_warning.empty()) << d.scale_warning;
}

}  // namespace
}  // namespace graspldm_ros::core
