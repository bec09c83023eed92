// Unit tests for core::repairMesh on closed primitives broken on purpose (open, split, flipped,
// in millimetres, with debris, hollow): the repair must give back the closed, outward solid
// with the original volume, and say what it did.
#include "graspldm_ros/core/mesh_repair.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "graspldm_ros/core/mesh_primitives.h"

#include "../support/mesh_edits.h"

namespace graspldm_ros::core {
namespace {

std::string joined(const std::vector<std::string>& parts) {
  std::string text;
  for (const auto& p : parts) text += p + "\n";
  return text;
}

bool mentions(const MeshRepairResult& r, const std::string& phrase) {
  return joined(r.applied).find(phrase) != std::string::npos;
}

Mesh keepTriangles(const Mesh& mesh, const std::vector<bool>& keep) {
  std::vector<int> kept;
  for (Eigen::Index t = 0; t < mesh.triangles().cols(); ++t) {
    if (keep[static_cast<std::size_t>(t)]) kept.push_back(static_cast<int>(t));
  }
  Eigen::Matrix3Xi triangles(3, static_cast<Eigen::Index>(kept.size()));
  for (std::size_t i = 0; i < kept.size(); ++i) {
    triangles.col(static_cast<Eigen::Index>(i)) = mesh.triangles().col(kept[i]);
  }
  return Mesh::fromArrays(mesh.vertices(), triangles);
}

using test_support::unshared;

Mesh flipSome(const Mesh& mesh, int every) {
  Eigen::Matrix3Xi t = mesh.triangles();
  for (Eigen::Index f = 0; f < t.cols(); f += every) std::swap(t(1, f), t(2, f));
  return Mesh::fromArrays(mesh.vertices(), t);
}

using test_support::concatenate;

void expectClosedWithVolume(const MeshRepairResult& r, double volume) {
  EXPECT_EQ(r.after.verdict, MeshVerdict::kOk) << r.summary() << "\n" << joined(r.after.findings());
  ASSERT_TRUE(r.mesh.check().closed) << r.mesh.check().describe();
  const MassProperties m = r.mesh.massProperties(1.0);
  EXPECT_FALSE(m.flipped) << "the repaired mesh must face outwards";
  EXPECT_NEAR(m.volume, volume, 1e-6 * volume);
}

const Mesh& cylinder() {
  static const Mesh mesh = makeCylinder(0.03, 0.09, 32);
  return mesh;
}

TEST(MeshRepair, ClosedMeshIsLeftAlone) {
  const MeshRepairResult r = repairMesh(cylinder());
  EXPECT_TRUE(r.applied.empty()) << joined(r.applied);
  EXPECT_EQ(r.summary(), "");
  EXPECT_TRUE(r.closed());
  EXPECT_EQ(r.mesh.numTriangles(), cylinder().numTriangles());
  EXPECT_TRUE(r.mesh.vertices().isApprox(cylinder().vertices()));
}

TEST(MeshRepair, BoxSideRemovedIsFilled) {
  const Mesh box = makeBox(Eigen::Vector3d(0.02, 0.03, 0.05), 2);  // 8 triangles per side
  // Remove the triangles of the +z side (their centroid is at the top).
  std::vector<bool> keep(box.numTriangles(), true);
  std::size_t removed = 0;
  for (Eigen::Index t = 0; t < box.triangles().cols(); ++t) {
    double z = 0.0;
    for (int k = 0; k < 3; ++k) z += box.vertices()(2, box.triangles()(k, t)) / 3.0;
    if (z > 0.05 - 1e-9) keep[static_cast<std::size_t>(t)] = false, ++removed;
  }
  ASSERT_EQ(removed, 8u);
  const Mesh open = keepTriangles(box, keep);
  ASSERT_EQ(diagnose(open).verdict, MeshVerdict::kPhysicsOnly);
  const MeshRepairResult r = repairMesh(open);
  EXPECT_TRUE(mentions(r, "filled 1 hole (8 edges)")) << joined(r.applied);
  expectClosedWithVolume(r, 0.04 * 0.06 * 0.1);
  EXPECT_EQ(r.summary(), "filled 1 hole (8 edges): closed now");
}

TEST(MeshRepair, CylinderCapRemovedIsFilled) {
  // The top cap is a fan of 32 triangles around a centre vertex: a 32-edge hole.
  std::vector<bool> keep(cylinder().numTriangles(), true);
  for (Eigen::Index t = 0; t < cylinder().triangles().cols(); ++t) {
    bool top = true;
    for (int k = 0; k < 3; ++k) top &= cylinder().vertices()(2, cylinder().triangles()(k, t)) > 0.0;
    if (top) keep[static_cast<std::size_t>(t)] = false;
  }
  const MeshRepairResult r = repairMesh(keepTriangles(cylinder(), keep));
  EXPECT_TRUE(mentions(r, "filled 1 hole (32 edges)")) << joined(r.applied);
  expectClosedWithVolume(r, cylinder().volume());
}

TEST(MeshRepair, HoleTooLongStaysOpenAndSaysSo) {
  std::vector<bool> keep(cylinder().numTriangles(), true);
  for (Eigen::Index t = 0; t < cylinder().triangles().cols(); ++t) {
    bool top = true;
    for (int k = 0; k < 3; ++k) top &= cylinder().vertices()(2, cylinder().triangles()(k, t)) > 0.0;
    if (top) keep[static_cast<std::size_t>(t)] = false;
  }
  MeshRepairOptions options;
  options.max_hole_edges = 16;
  const MeshRepairResult r = repairMesh(keepTriangles(cylinder(), keep), options);
  EXPECT_TRUE(r.applied.empty()) << joined(r.applied);
  EXPECT_EQ(r.after.verdict, MeshVerdict::kPhysicsOnly);
  EXPECT_EQ(r.after.boundary_edges, 32u);
  EXPECT_EQ(r.summary(), "open (32 boundary edges): mass from its convex hull");
}

TEST(MeshRepair, SplitTrianglesAreWelded) {
  const Mesh sphere = makeIcosphere(0.04, 2);
  const Mesh split = unshared(sphere);
  ASSERT_EQ(split.numVertices(), 3 * sphere.numTriangles());
  const MeshRepairResult r = repairMesh(split);
  EXPECT_EQ(r.mesh.numVertices(), sphere.numVertices());
  EXPECT_TRUE(mentions(r, "merged " + std::to_string(split.numVertices() - sphere.numVertices()) +
                              " duplicate vertices"))
      << joined(r.applied);
  expectClosedWithVolume(r, sphere.volume());
}

TEST(MeshRepair, SomeFlippedFacesAreReoriented) {
  const Mesh sphere = makeIcosphere(0.04, 2);  // 320 triangles
  const MeshRepairResult r = repairMesh(flipSome(sphere, 7));
  EXPECT_TRUE(mentions(r, "reoriented 46 flipped triangles")) << joined(r.applied);
  EXPECT_FALSE(mentions(r, "inverted"));
  expectClosedWithVolume(r, sphere.volume());
}

TEST(MeshRepair, InvertedMeshIsFlipped) {
  const MeshRepairResult r = repairMesh(cylinder().flipped());
  EXPECT_EQ(joined(r.applied), "flipped the inverted mesh\n");
  expectClosedWithVolume(r, cylinder().volume());
  // Mostly flipped faces on an inverted mesh: the majority wins, then the whole turns out.
  const MeshRepairResult mixed = repairMesh(flipSome(cylinder().flipped(), 5));
  EXPECT_TRUE(mentions(mixed, "reoriented")) << joined(mixed.applied);
  EXPECT_TRUE(mentions(mixed, "flipped the inverted mesh")) << joined(mixed.applied);
  expectClosedWithVolume(mixed, cylinder().volume());
}

TEST(MeshRepair, MillimetresAreRescaledUnlessKept) {
  const Mesh mm = cylinder().scaled(1000.0);
  const MeshRepairResult r = repairMesh(mm);
  EXPECT_DOUBLE_EQ(r.unit_scale, 0.001);
  EXPECT_TRUE(mentions(r, "rescaled by 0.001 (largest extent 90, taken as millimetres)"))
      << joined(r.applied);
  expectClosedWithVolume(r, cylinder().volume());
  EXPECT_TRUE(r.after.scale_warning.empty()) << r.after.scale_warning;

  MeshRepairOptions keep;
  keep.unit_policy = UnitPolicy::kKeep;
  const MeshRepairResult kept = repairMesh(mm, keep);
  EXPECT_DOUBLE_EQ(kept.unit_scale, 1.0);
  EXPECT_TRUE(kept.applied.empty());
  EXPECT_NE(kept.summary().find("scale 0.001?"), std::string::npos) << kept.summary();
  EXPECT_EQ(parseUnitPolicy("keep"), UnitPolicy::kKeep);
  EXPECT_THROW(parseUnitPolicy("mm"), std::invalid_argument);
}

TEST(MeshRepair, DebrisIsDropped) {
  // A 2 mm speck next to the can: far below 1 % of the area.
  const Mesh speck = makeBox(Eigen::Vector3d::Constant(0.001))
                         .transformed(Eigen::Isometry3d(Eigen::Translation3d(0.1, 0.0, 0.0)));
  const MeshRepairResult r = repairMesh(concatenate(cylinder(), speck));
  EXPECT_TRUE(mentions(r, "dropped 1 small component")) << joined(r.applied);
  EXPECT_EQ(r.mesh.numTriangles(), cylinder().numTriangles());
  expectClosedWithVolume(r, cylinder().volume());

  MeshRepairOptions keep_all;
  keep_all.min_component_area_share = 0.0;
  const MeshRepairResult all = repairMesh(concatenate(cylinder(), speck), keep_all);
  EXPECT_EQ(all.after.components, 2u);
  expectClosedWithVolume(all, cylinder().volume() + 0.002 * 0.002 * 0.002);
}

TEST(MeshRepair, TwoObjectsAreBothKeptAndTurnedOut) {
  const Mesh other = makeBox(Eigen::Vector3d::Constant(0.03))
                         .transformed(Eigen::Isometry3d(Eigen::Translation3d(0.2, 0.0, 0.0)));
  const MeshRepairResult r = repairMesh(concatenate(cylinder(), other.flipped()));
  EXPECT_TRUE(mentions(r, "turned 1 component the right way out")) << joined(r.applied);
  EXPECT_EQ(r.after.components, 2u);
  expectClosedWithVolume(r, cylinder().volume() + 0.06 * 0.06 * 0.06);
}

TEST(MeshRepair, CavityFacesInwards) {
  // A hollow box: the inner shell must face inwards, whichever way it came in.
  const Mesh outer = makeBox(Eigen::Vector3d::Constant(0.04));
  const Mesh inner = makeBox(Eigen::Vector3d::Constant(0.02));
  const double volume = 0.08 * 0.08 * 0.08 - 0.04 * 0.04 * 0.04;
  for (const bool inner_inwards : {true, false}) {
    SCOPED_TRACE(inner_inwards);
    const Mesh hollow = concatenate(outer, inner_inwards ? inner.flipped() : inner);
    const MeshRepairResult r = repairMesh(hollow);
    EXPECT_TRUE(mentions(r, "kept 1 inner shell facing inwards")) << joined(r.applied);
    expectClosedWithVolume(r, volume);
  }
}

TEST(MeshRepair, DegenerateAndRepeatedTrianglesAreDropped) {
  const Mesh& c = cylinder();
  Eigen::Matrix3Xi t(3, c.triangles().cols() + 2);
  t << c.triangles(), c.triangles().col(0), Eigen::Vector3i(0, 0, 1);
  const MeshRepairResult r = repairMesh(Mesh::fromArrays(c.vertices(), t));
  EXPECT_TRUE(mentions(r, "dropped 1 degenerate triangle")) << joined(r.applied);
  EXPECT_TRUE(mentions(r, "dropped 1 repeated triangle")) << joined(r.applied);
  expectClosedWithVolume(r, c.volume());
}

TEST(MeshRepair, UnusableMeshThrows) {
  Eigen::Matrix3Xd v(3, 3);
  v << 0, 1, 2, 0, 0, 0, 0, 0, 0;  // collinear
  Eigen::Matrix3Xi t(3, 1);
  t << 0, 1, 2;
  EXPECT_THROW(repairMesh(Mesh::fromArrays(v, t)), MeshError);
}

TEST(MeshRepair, Deterministic) {
  const Mesh broken = flipSome(unshared(makeIcosphere(0.03, 2)), 3);
  const MeshRepairResult a = repairMesh(broken);
  const MeshRepairResult b = repairMesh(broken);
  EXPECT_EQ(a.mesh.vertices(), b.mesh.vertices());
  EXPECT_EQ(a.mesh.triangles(), b.mesh.triangles());
  EXPECT_EQ(a.applied, b.applied);
}

TEST(MeshRepair, WindingNumber) {
  EXPECT_NEAR(windingNumber(cylinder(), Eigen::Vector3d(0.0, 0.0, 0.01)), 1.0, 1e-9);
  EXPECT_NEAR(windingNumber(cylinder(), Eigen::Vector3d(0.1, 0.0, 0.0)), 0.0, 1e-9);
  EXPECT_NEAR(windingNumber(cylinder().flipped(), Eigen::Vector3d::Zero()), -1.0, 1e-9);
}

}  // namespace
}  // namespace graspldm_ros::core
