// Unit tests for core::Mesh: topology checks, mass properties against closed-form solids and
// against the shared ACRONYM Mug (whose file stores the values computed by ACRONYM itself).
#include "graspldm_ros/core/mesh.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "../support/temp_dir.h"

#include "graspldm_ros/data/acronym_file.h"

#ifndef GRASPLDM_SHARED_DIR
#error "GRASPLDM_SHARED_DIR must be defined (path of the shared folder with data/acronym)"
#endif

namespace graspldm_ros::core {
namespace {

namespace fs = std::filesystem;

using graspldm_ros::test_support::TempDir;

/// Axis-aligned box [0,sx]×[0,sy]×[0,sz], triangles counter-clockwise seen from outside.
Mesh box(double sx, double sy, double sz) {
  Eigen::Matrix3Xd v(3, 8);
  for (int i = 0; i < 8; ++i) {
    v.col(i) << (i & 1 ? sx : 0.0), (i & 2 ? sy : 0.0), (i & 4 ? sz : 0.0);
  }
  Eigen::Matrix3Xi t(3, 12);
  t << 0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1,  //
      2, 3, 5, 7, 1, 5, 7, 6, 4, 6, 3, 7,   //
      3, 1, 7, 6, 5, 4, 3, 7, 6, 2, 7, 5;
  return Mesh::fromArrays(v, t);
}

Mesh unitCube() { return box(1.0, 1.0, 1.0); }

/// Removes triangle columns [first, first + count).
Mesh withoutTriangles(const Mesh& mesh, int first, int count) {
  Eigen::Matrix3Xi t(3, mesh.triangles().cols() - count);
  int k = 0;
  for (int i = 0; i < mesh.triangles().cols(); ++i) {
    if (i < first || i >= first + count) t.col(k++) = mesh.triangles().col(i);
  }
  return Mesh::fromArrays(mesh.vertices(), t);
}

TEST(Mesh, UnitCubeFromArrays) {
  const Mesh cube = unitCube();
  const MeshCheck report = cube.check();
  EXPECT_TRUE(report.closed) << report.describe();
  EXPECT_EQ(report.num_vertices, 8u);
  EXPECT_EQ(report.num_triangles, 12u);
  EXPECT_EQ(report.num_edges, 18u);
  EXPECT_EQ(report.boundary_edges, 0u);
  EXPECT_EQ(report.describe(), "closed: 12 triangles, 8 vertices");

  const double density = 2.5;
  const MassProperties mp = cube.massProperties(density);
  EXPECT_FALSE(mp.flipped);
  EXPECT_NEAR(mp.volume, 1.0, 1e-12);
  EXPECT_NEAR(mp.mass, density, 1e-12);
  EXPECT_TRUE(mp.com.isApprox(Eigen::Vector3d::Constant(0.5), 1e-12));
  const Eigen::Matrix3d expected = Eigen::Matrix3d::Identity() * density / 6.0;
  EXPECT_TRUE(mp.inertia.isApprox(expected, 1e-12)) << mp.inertia;
  EXPECT_NEAR(cube.volume(), 1.0, 1e-12);
  EXPECT_TRUE(cube.centerOfMass().isApprox(Eigen::Vector3d::Constant(0.5), 1e-12));
  EXPECT_TRUE(cube.inertia(density).isApprox(expected, 1e-12));
  EXPECT_NEAR(cube.surfaceArea(), 6.0, 1e-12);
}

TEST(Mesh, ScaledCube) {
  const double s = 0.2, density = 150.0;
  const Mesh cube = unitCube().scaled(s);
  const MassProperties mp = cube.massProperties(density);
  const double m = density * s * s * s;
  EXPECT_NEAR(mp.volume, s * s * s, 1e-15);
  EXPECT_NEAR(mp.mass, m, 1e-12);
  EXPECT_TRUE(mp.com.isApprox(Eigen::Vector3d::Constant(0.5 * s), 1e-12));
  EXPECT_TRUE(mp.inertia.isApprox(Eigen::Matrix3d::Identity() * m * s * s / 6.0, 1e-12));
  EXPECT_THROW(unitCube().scaled(-1.0), MeshError);
  EXPECT_THROW(unitCube().scaled(0.0), MeshError);
}

TEST(Mesh, CubeObjRoundTrip) {
  TempDir dir;
  const std::string path = dir.file("cube.obj");
  unitCube().scaled(0.1).save(path);
  const Mesh loaded = Mesh::load(path, 10.0);
  EXPECT_EQ(loaded.numVertices(), 8u);
  EXPECT_EQ(loaded.numTriangles(), 12u);
  EXPECT_TRUE(loaded.check().closed) << loaded.check().describe();
  const MassProperties mp = loaded.massProperties(1.0);
  // assimp reads single precision: 0.1 is not exact in float.
  EXPECT_NEAR(mp.volume, 1.0, 1e-6);
  EXPECT_TRUE(mp.com.isApprox(Eigen::Vector3d::Constant(0.5), 1e-6));
  EXPECT_TRUE(mp.inertia.isApprox(Eigen::Matrix3d::Identity() / 6.0, 1e-6));
}

TEST(Mesh, AsciiStlWithUnsharedVerticesIsMerged) {
  // STL stores three fresh vertices per facet; topology only exists after merging positions.
  TempDir dir;
  const std::string path = dir.file("cube.stl");
  const Mesh cube = unitCube();
  {
    std::ofstream out(path);
    out << "solid cube\n";
    for (int t = 0; t < 12; ++t) {
      out << " facet normal 0 0 0\n  outer loop\n";
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d p = cube.vertices().col(cube.triangles()(k, t));
        out << "   vertex " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
      }
      out << "  endloop\n endfacet\n";
    }
    out << "endsolid cube\n";
  }
  const Mesh loaded = Mesh::load(path);
  EXPECT_EQ(loaded.numVertices(), 8u);
  EXPECT_TRUE(loaded.check().closed) << loaded.check().describe();
  EXPECT_NEAR(loaded.volume(), 1.0, 1e-12);
}

TEST(Mesh, ObjWithNormalsAndPolygonsIsMergedAndTriangulated) {
  // Quads with per-face normals: assimp splits corners by normal, Mesh::load merges them back.
  TempDir dir;
  const std::string path = dir.file("quads.obj");
  {
    std::ofstream out(path);
    out << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
        << "vn 0 0 -1\nvn 0 0 1\nvn 0 -1 0\nvn 0 1 0\nvn -1 0 0\nvn 1 0 0\n"
        << "f 1//1 3//1 4//1 2//1\nf 5//2 6//2 8//2 7//2\nf 1//3 2//3 6//3 5//3\n"
        << "f 3//4 7//4 8//4 4//4\nf 1//5 5//5 7//5 3//5\nf 2//6 4//6 8//6 6//6\n";
  }
  const Mesh loaded = Mesh::load(path, 2.0);
  EXPECT_EQ(loaded.numVertices(), 8u);
  EXPECT_EQ(loaded.numTriangles(), 12u);
  EXPECT_TRUE(loaded.check().closed) << loaded.check().describe();
  EXPECT_NEAR(loaded.volume(), 8.0, 1e-12);
  EXPECT_TRUE(loaded.centerOfMass().isApprox(Eigen::Vector3d::Ones(), 1e-12));
}

TEST(Mesh, TranslatedRotatedBox) {
  const double a = 0.1, b = 0.2, c = 0.3, density = 700.0;
  // Centre the box on the origin, then move it to an arbitrary pose.
  Eigen::Isometry3d centre = Eigen::Isometry3d::Identity();
  centre.translation() = Eigen::Vector3d(-a / 2, -b / 2, -c / 2);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) *
                   Eigen::AngleAxisd(-1.1, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(1.5, -2.0, 0.25);
  const Mesh moved = box(a, b, c).transformed(pose * centre);

  const MassProperties mp = moved.massProperties(density);
  const double m = density * a * b * c;
  EXPECT_NEAR(mp.volume, a * b * c, 1e-14);
  EXPECT_NEAR(mp.mass, m, 1e-10);
  EXPECT_LT((mp.com - pose.translation()).norm(), 1e-12);
  const Eigen::Matrix3d body =
      Eigen::Vector3d(b * b + c * c, a * a + c * c, a * a + b * b).asDiagonal() * (m / 12.0);
  const Eigen::Matrix3d expected = pose.linear() * body * pose.linear().transpose();
  EXPECT_LT((mp.inertia - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.norm()) << mp.inertia;
  // A rotated box has non-zero products of inertia: make sure we test the off-diagonal sign.
  EXPECT_GT(std::abs(expected(0, 1)), 1e-3 * expected.norm());

  const Eigen::AlignedBox3d bounds = box(a, b, c).boundingBox();
  EXPECT_TRUE(bounds.min().isApprox(Eigen::Vector3d::Zero()));
  EXPECT_TRUE(bounds.max().isApprox(Eigen::Vector3d(a, b, c)));
}

TEST(Mesh, OffDiagonalSignIsStandard) {
  // Two unit cubes touching along an edge, at (0,0,0) and (1,1,0): about their joint COM
  // (1, 1, 0.5) the mass lies in the +x+y and -x-y quadrants, so ∫xy dm > 0 and the standard
  // tensor's (0,1) entry must be negative.
  Eigen::Isometry3d shift = Eigen::Isometry3d::Identity();
  shift.translation() = Eigen::Vector3d(1, 1, 0);
  const Mesh a = unitCube();
  const Mesh b = unitCube().transformed(shift);
  Eigen::Matrix3Xd v(3, 16);
  v << a.vertices(), b.vertices();
  Eigen::Matrix3Xi t(3, 24);
  t << a.triangles(), (b.triangles().array() + 8).matrix();
  const Mesh pair = Mesh::fromArrays(v, t);
  ASSERT_TRUE(pair.check().closed) << pair.check().describe();
  const MassProperties mp = pair.massProperties(1.0);
  EXPECT_TRUE(mp.com.isApprox(Eigen::Vector3d(1.0, 1.0, 0.5), 1e-12));
  // Each cube's centre is at ±(0.5, 0.5, 0) from the COM: ∫xy dm = 2 · 1 · 0.25 = 0.5.
  EXPECT_NEAR(mp.inertia(0, 1), -0.5, 1e-12);
  EXPECT_NEAR(mp.inertia(1, 0), -0.5, 1e-12);
  EXPECT_NEAR(mp.inertia(0, 2), 0.0, 1e-12);
}

TEST(Mesh, InwardOrientedCubeIsFlipped) {
  const Mesh inside_out = unitCube().flipped();
  EXPECT_TRUE(inside_out.check().closed);
  const MassProperties mp = inside_out.massProperties(1.0);
  EXPECT_TRUE(mp.flipped);
  EXPECT_NE(mp.note.find("flipped"), std::string::npos);
  EXPECT_NEAR(mp.volume, 1.0, 1e-12);
  EXPECT_TRUE(mp.com.isApprox(Eigen::Vector3d::Constant(0.5), 1e-12));
  EXPECT_TRUE(mp.inertia.isApprox(Eigen::Matrix3d::Identity() / 6.0, 1e-12));
}

TEST(Mesh, CubeWithoutAFaceIsOpen) {
  const Mesh open = withoutTriangles(unitCube(), 0, 2);  // the z = 0 face
  const MeshCheck report = open.check();
  EXPECT_FALSE(report.closed);
  EXPECT_EQ(report.boundary_edges, 4u);
  EXPECT_EQ(report.non_manifold_edges, 0u);
  EXPECT_EQ(report.inconsistent_edges, 0u);
  EXPECT_NE(report.describe().find("4 boundary edges"), std::string::npos) << report.describe();
  try {
    open.massProperties(1.0);
    FAIL() << "expected MeshError";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("4 boundary edges"), std::string::npos) << e.what();
  }
  EXPECT_THROW(open.volume(), MeshError);
  EXPECT_THROW(open.centerOfMass(), MeshError);
  EXPECT_THROW(open.inertia(1.0), MeshError);
}

TEST(Mesh, InconsistentOrientationIsDetected) {
  Eigen::Matrix3Xi t = unitCube().triangles();
  t.col(3).tail<2>().reverseInPlace();  // flip one triangle
  const MeshCheck report = Mesh::fromArrays(unitCube().vertices(), t).check();
  EXPECT_FALSE(report.closed);
  EXPECT_EQ(report.inconsistent_edges, 3u);
  EXPECT_EQ(report.boundary_edges, 0u);
  EXPECT_NE(report.describe().find("3 inconsistently oriented edges"), std::string::npos);
}

TEST(Mesh, NonManifoldEdgeIsDetected) {
  Eigen::Matrix3Xd v(3, 5);
  v << 0, 1, 0, 0, 0,  //
      0, 0, 1, -1, 0,  //
      0, 0, 0, 0, 1;
  Eigen::Matrix3Xi t(3, 3);
  t << 0, 1, 0,  //
      1, 0, 1,   //
      2, 3, 4;   // three triangles on edge 0-1
  const MeshCheck report = Mesh::fromArrays(v, t).check();
  EXPECT_EQ(report.non_manifold_edges, 1u);
  EXPECT_EQ(report.boundary_edges, 6u);
  EXPECT_FALSE(report.closed);
}

TEST(Mesh, DegenerateTriangleIsDetected) {
  // Insert the midpoint m of edge 0-1 into triangle (0,1,5), splitting it into (0,m,5) and
  // (m,1,5), and close the resulting T-junction with the zero-area sliver (0,1,m): the mesh stays
  // watertight and consistently oriented, only the sliver is wrong.
  const Mesh cube = unitCube();
  Eigen::Matrix3Xd v(3, 9);
  v << cube.vertices(), Eigen::Vector3d(0.5, 0, 0);
  const int m = 8;
  Eigen::Matrix3Xi t(3, 14);
  int k = 0;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector3i tri = cube.triangles().col(i);
    if (tri == Eigen::Vector3i(0, 1, 5)) {
      t.col(k++) = Eigen::Vector3i(0, m, 5);
      t.col(k++) = Eigen::Vector3i(m, 1, 5);
      t.col(k++) = Eigen::Vector3i(0, 1, m);  // zero area; edges 0→1, 1→m, m→0
    } else {
      t.col(k++) = tri;
    }
  }
  ASSERT_EQ(k, 14);
  const Mesh mesh = Mesh::fromArrays(v, t);
  const MeshCheck report = mesh.check();
  EXPECT_EQ(report.degenerate_triangles, 1u) << report.describe();
  EXPECT_EQ(report.boundary_edges, 0u) << report.describe();
  EXPECT_EQ(report.inconsistent_edges, 0u) << report.describe();
  EXPECT_FALSE(report.closed);
  EXPECT_NE(report.describe().find("1 degenerate triangle"), std::string::npos);
  try {
    mesh.massProperties(1.0);
    FAIL() << "expected MeshError";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("degenerate"), std::string::npos) << e.what();
  }

  // A repeated index is degenerate too.
  Eigen::Matrix3Xi repeated(3, 1);
  repeated << 0, 0, 1;
  EXPECT_EQ(Mesh::fromArrays(cube.vertices(), repeated).check().degenerate_triangles, 1u);
}

TEST(Mesh, FromArraysRejectsBadInput) {
  Eigen::Matrix3Xd v = Eigen::Matrix3Xd::Zero(3, 3);
  Eigen::Matrix3Xi t(3, 1);
  t << 0, 1, 3;
  EXPECT_THROW(Mesh::fromArrays(v, t), MeshError);
  t << 0, 1, -1;
  EXPECT_THROW(Mesh::fromArrays(v, t), MeshError);
  t << 0, 1, 2;
  v(0, 0) = std::nan("");
  EXPECT_THROW(Mesh::fromArrays(v, t), MeshError);
  EXPECT_FALSE(Mesh().check().closed);
  EXPECT_THROW(Mesh().massProperties(1.0), MeshError);
}

TEST(Mesh, LoadErrors) {
  TempDir dir;
  const std::string missing = dir.file("no_such_mesh.obj");
  try {
    Mesh::load(missing);
    FAIL() << "expected MeshError";
  } catch (const MeshError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(missing), std::string::npos) << msg;
    EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;
  }

  const std::string garbage = dir.file("garbage.ply");
  std::ofstream(garbage) << "this is not a mesh\n";
  try {
    Mesh::load(garbage);
    FAIL() << "expected MeshError";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find(garbage), std::string::npos) << e.what();
  }

  const std::string no_faces = dir.file("points.obj");
  std::ofstream(no_faces) << "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  try {
    Mesh::load(no_faces);
    FAIL() << "expected MeshError";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find(no_faces), std::string::npos) << e.what();
  }
  EXPECT_THROW(Mesh::load(dir.file("x.obj"), -1.0), MeshError);
}

TEST(Mesh, SaveToUnwritablePathThrows) {
  EXPECT_THROW(unitCube().save("/nonexistent_dir_graspldm/cube.obj"), MeshError);
}

TEST(Mesh, SharedMugMatchesAcronymFile) {
  const std::string root = std::string(GRASPLDM_SHARED_DIR) + "/data/acronym";
  const data::AcronymGrasps file =
      data::readAcronym(root + "/Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903.h5");
  const data::AcronymObject& object = file.object;
  const Mesh mug = Mesh::load(object.meshPath(root), object.scale);
  const MeshCheck report = mug.check();
  ASSERT_TRUE(report.closed) << report.describe();

  const MassProperties mp = mug.massProperties(object.density);
  EXPECT_FALSE(mp.flipped);
  EXPECT_NEAR(mp.volume, object.volume, 1e-3 * object.volume);
  EXPECT_NEAR(mp.mass, object.mass, 1e-3 * object.mass);
  EXPECT_NEAR(mp.mass, object.density * mp.volume, 1e-12 * object.mass);
  // COM relative to its norm (its x component is nearly zero).
  EXPECT_LT((mp.com - object.com).norm(), 1e-3 * object.com.norm())
      << "mesh " << mp.com.transpose() << " file " << object.com.transpose();
  const Eigen::Matrix3d expected = data::inertiaFromAcronym(object.inertia);
  EXPECT_LT((mp.inertia - expected).norm(), 1e-2 * expected.norm())
      << "mesh\n"
      << mp.inertia << "\nfile (standard sign)\n"
      << expected;
  // The raw stored tensor must NOT match when off-diagonals are significant: pins the convention.
  EXPECT_GT((mp.inertia - object.inertia).norm(), 2e-2 * expected.norm());
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(mp.inertia(i, i), expected(i, i), 1e-2 * expected(i, i));
  }
  RecordProperty("mesh_volume", std::to_string(mp.volume));
}

}  // namespace
}  // namespace graspldm_ros::core
