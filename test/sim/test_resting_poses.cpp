// Unit tests for sim::restingPoses on solids whose resting poses are known in closed form
// (box, cube, cylinder, cone, sphere, tilted and open inputs), the built-in primitives (each
// must keep its upright, or packed scenes would change), and the shared YCB dev meshes loaded
// as object sets load them.
#include "graspldm_ros/sim/resting_poses.h"

#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "graspldm_ros/core/mesh_primitives.h"
#include "graspldm_ros/sim/scene_builder.h"

namespace graspldm_ros::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string lines(const RestingAnalysis& a) {
  std::string text;
  for (const auto& line : a.describe()) text += line + "\n";
  return text;
}

double totalProbability(const RestingAnalysis& a) {
  double total = 0.0;
  for (const RestingPose& p : a.poses) total += p.probability;
  return total;
}

/// Every pose puts the mesh's lowest point on z = 0 with the COM above the origin, the face
/// normal turned to −z, and the COM at its stated height.
void expectPosesConsistent(const core::Mesh& mesh, const RestingAnalysis& a) {
  EXPECT_NEAR(totalProbability(a), 1.0, 1e-9) << lines(a);
  for (const RestingPose& p : a.poses) {
    const Eigen::Matrix3Xd world = (p.pose * mesh.vertices().colwise().homogeneous()).eval();
    EXPECT_NEAR(world.row(2).minCoeff(), 0.0, 1e-12);
    const Eigen::Vector3d com = p.pose * a.com;
    EXPECT_NEAR(com.x(), 0.0, 1e-12);
    EXPECT_NEAR(com.y(), 0.0, 1e-12);
    EXPECT_NEAR(com.z(), p.com_height, 1e-9);
    EXPECT_TRUE((p.pose.linear() * p.normal).isApprox(-Eigen::Vector3d::UnitZ(), 1e-9));
    EXPECT_GE(p.tip_angle, RestingOptions().min_tip_angle);
  }
}

/// A cone along z with its base (radius r) on z = 0 and the apex at z = h.
core::Mesh cone(double r, double h, int segments) {
  Eigen::Matrix3Xd v(3, segments + 2);
  Eigen::Matrix3Xi t(3, 2 * segments);
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * kPi * i / segments;
    v.col(i) = Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.0);
  }
  v.col(segments) = Eigen::Vector3d(0.0, 0.0, h);  // apex
  v.col(segments + 1) = Eigen::Vector3d::Zero();   // base centre
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    t.col(i) = Eigen::Vector3i(i, j, segments);
    t.col(segments + i) = Eigen::Vector3i(j, i, segments + 1);
  }
  return core::Mesh::fromArrays(v, t);
}

/// Solid angle share of a disc of radius r seen from distance d on its axis.
double discShare(double r, double d) { return 0.5 * (1.0 - d / std::hypot(d, r)); }

TEST(RestingPoses, BoxHasSixFacesByArea) {
  const core::Mesh box = core::makeBox(Eigen::Vector3d(0.02, 0.03, 0.05));
  const RestingAnalysis a = restingPoses(box);
  ASSERT_EQ(a.poses.size(), 6u) << lines(a);
  EXPECT_EQ(a.faces, 6u);
  expectPosesConsistent(box, a);
  // The largest faces (normal ±x, 6 × 10 cm) are the likeliest, then ±y, then ±z.
  for (int i = 0; i < 6; ++i) {
    const int axis = i < 2 ? 0 : (i < 4 ? 1 : 2);
    EXPECT_NEAR(std::abs(a.poses[static_cast<std::size_t>(i)].normal[axis]), 1.0, 1e-12) << i;
    EXPECT_EQ(a.poses[static_cast<std::size_t>(i)].hull_facets, 1u);  // qhull merged the pair
  }
  EXPECT_NEAR(a.poses[0].probability, a.poses[1].probability, 1e-12);
  EXPECT_GT(a.poses[1].probability, a.poses[2].probability);
  EXPECT_GT(a.poses[3].probability, a.poses[4].probability);
  ASSERT_GE(a.upright, 0);
  EXPECT_TRUE(a.poses[static_cast<std::size_t>(a.upright)].normal.isApprox(
      -Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_NEAR(a.poses[static_cast<std::size_t>(a.upright)].com_height, 0.05, 1e-12);
  EXPECT_NEAR(a.upright_tilt, 0.0, 1e-12);
  EXPECT_TRUE(a.poses[static_cast<std::size_t>(a.upright)].pose.linear().isIdentity(1e-12));
}

TEST(RestingPoses, CubeFacesAreEquallyLikely) {
  const core::Mesh cube = core::makeBox(Eigen::Vector3d::Constant(0.025), 3);
  const RestingAnalysis a = restingPoses(cube);
  ASSERT_EQ(a.poses.size(), 6u) << lines(a);
  for (const RestingPose& p : a.poses) {
    EXPECT_NEAR(p.probability, 1.0 / 6.0, 1e-9);
    EXPECT_NEAR(p.tip_angle, kPi / 4.0, 1e-9);  // tips when the diagonal is vertical
  }
}

TEST(RestingPoses, CylinderCapsAndSides) {
  // 32 segments: each side facet is a flat strip the can rests on (it tips at 5.6 degrees).
  const core::Mesh can = core::makeCylinder(0.03, 0.09, 32);
  const RestingAnalysis a = restingPoses(can);
  ASSERT_EQ(a.poses.size(), 34u) << lines(a);
  expectPosesConsistent(can, a);
  double caps = 0.0;
  int num_caps = 0;
  for (const RestingPose& p : a.poses) {
    if (std::abs(p.normal.z()) > 0.999) {
      caps += p.probability;
      ++num_caps;
      EXPECT_NEAR(p.com_height, 0.045, 1e-12);
    } else {
      EXPECT_NEAR(p.tip_angle, kPi / 32.0, 1e-9);
    }
  }
  EXPECT_EQ(num_caps, 2);
  // A 32-gon cap covers a little less than the disc.
  EXPECT_NEAR(caps, 2.0 * discShare(0.03, 0.045), 0.01);
  EXPECT_LT(caps, 2.0 * discShare(0.03, 0.045));
  ASSERT_GE(a.upright, 0);
  EXPECT_NEAR(a.poses[static_cast<std::size_t>(a.upright)].normal.z(), -1.0, 1e-12);

  // 256 segments: strips 1.4 degrees apart, so up to three merge into one face (the 2 degree
  // coplanar angle; such a face tips at 2.1 degrees, a lone strip at 0.7, below the margin), and
  // no face is lower than its neighbours by more than rounding: the can lies on its side.
  const core::Mesh round = core::makeCylinder(0.03, 0.09, 256);
  const RestingAnalysis r = restingPoses(round);
  std::size_t sides = 0;
  double side = 0.0;
  for (const RestingPose& p : r.poses) {
    if (std::abs(p.normal.z()) < 1e-9) {
      side += p.probability, ++sides;
    }
  }
  EXPECT_EQ(sides + 2, r.poses.size()) << lines(r);
  EXPECT_GE(sides, 64u) << lines(r);  // 82: most faces merge three strips
  EXPECT_NEAR(side, 1.0 - 2.0 * discShare(0.03, 0.045), 0.01) << lines(r);
  EXPECT_NEAR(totalProbability(r), 1.0, 1e-9);
}

TEST(RestingPoses, ConeRestsOnItsBase) {
  const core::Mesh c = cone(0.03, 0.08, 32);
  const RestingAnalysis a = restingPoses(c);
  expectPosesConsistent(c, a);
  ASSERT_FALSE(a.poses.empty());
  // The base is the likeliest single pose: the COM is a quarter of the height above it.
  EXPECT_NEAR(a.poses[0].normal.z(), -1.0, 1e-12) << lines(a);
  EXPECT_NEAR(a.poses[0].com_height, 0.02, 1e-12);
  EXPECT_NEAR(a.poses[0].probability, discShare(0.03, 0.02), 0.01);
  EXPECT_EQ(a.upright, 0);
  EXPECT_TRUE(a.poses[0].pose.linear().isIdentity(1e-12));
  // On its side a cone lies along a generator line: with the COM above it, each of the 32
  // flanks is a (narrow) resting face, all equally likely.
  ASSERT_EQ(a.poses.size(), 33u) << lines(a);
  for (std::size_t i = 2; i < a.poses.size(); ++i) {
    EXPECT_NEAR(a.poses[i].probability, a.poses[1].probability, 1e-9);
  }
}

TEST(RestingPoses, TiltedInputKeepsItsPosesButNotUpright) {
  const core::Mesh box = core::makeBox(Eigen::Vector3d(0.02, 0.03, 0.05));
  const RestingAnalysis straight = restingPoses(box);
  for (const double degrees : {30.0, 5.0}) {
    SCOPED_TRACE(degrees);
    Eigen::Isometry3d tilt(Eigen::AngleAxisd(degrees * kPi / 180.0, Eigen::Vector3d::UnitX()));
    tilt.translation() = Eigen::Vector3d(0.3, -0.1, 0.2);
    const core::Mesh tilted = box.transformed(tilt);
    const RestingAnalysis a = restingPoses(tilted);
    ASSERT_EQ(a.poses.size(), 6u) << lines(a);
    expectPosesConsistent(tilted, a);
    for (std::size_t i = 0; i < 6; ++i) {
      EXPECT_NEAR(a.poses[i].probability, straight.poses[i].probability, 1e-9);
      EXPECT_NEAR(a.poses[i].com_height, straight.poses[i].com_height, 1e-9);
    }
    if (degrees > 10.0) {
      EXPECT_EQ(a.upright, -1) << "upright is 30 degrees off a face";
    } else {
      ASSERT_GE(a.upright, 0);
      EXPECT_NEAR(a.upright_tilt, 5.0 * kPi / 180.0, 1e-9);
    }
  }
}

TEST(RestingPoses, SphereSettlesNextToItsPole) {
  const core::Mesh ball = core::makeIcosphere(0.03, 2);
  const RestingAnalysis a = restingPoses(ball);
  EXPECT_EQ(a.poses.size(), 320u);
  expectPosesConsistent(ball, a);
  ASSERT_GE(a.upright, 0);
  EXPECT_LT(a.upright_tilt, 10.0 * kPi / 180.0);
}

TEST(RestingPoses, OpenMeshUsesTheHullsCentreOfMass) {
  // A box shifted off the origin with its top missing: the hull is the box, and so is the COM.
  const core::Mesh box = core::makeBox(Eigen::Vector3d(0.02, 0.03, 0.05))
                             .transformed(Eigen::Isometry3d(Eigen::Translation3d(0.1, 0.2, 0.3)));
  Eigen::Matrix3Xi t(3, 10);
  int k = 0;
  for (Eigen::Index f = 0; f < 12; ++f) {
    double z = 0.0;
    for (int j = 0; j < 3; ++j) z += box.vertices()(2, box.triangles()(j, f)) / 3.0;
    if (z < 0.35 - 1e-9) t.col(k++) = box.triangles().col(f);
  }
  ASSERT_EQ(k, 10);
  const core::Mesh open = core::Mesh::fromArrays(box.vertices(), t);
  ASSERT_FALSE(open.check().closed);
  const RestingAnalysis a = restingPoses(open);
  EXPECT_TRUE(a.com.isApprox(Eigen::Vector3d(0.1, 0.2, 0.3), 1e-12)) << a.com.transpose();
  EXPECT_EQ(a.poses.size(), 6u);
}

TEST(RestingPoses, BadInputsThrow) {
  Eigen::Matrix3Xd flat(3, 4);
  flat << 0, 1, 0, 1, 0, 0, 1, 1, 0, 0, 0, 0;
  Eigen::Matrix3Xi t(3, 2);
  t << 0, 1, 1, 3, 2, 2;
  EXPECT_THROW(restingPoses(core::Mesh::fromArrays(flat, t), Eigen::Vector3d(0.5, 0.5, 0.0)),
               core::MeshError);
  const core::Mesh box = core::makeBox(Eigen::Vector3d::Constant(0.02));
  EXPECT_THROW(restingPoses(box, Eigen::Vector3d(0.1, 0.0, 0.0)), std::invalid_argument);
  RestingOptions bad;
  bad.min_tip_angle = -1.0;
  EXPECT_THROW(restingPoses(box, bad), std::invalid_argument);
}

TEST(RestingPoses, BuiltinPrimitivesStayUpright) {
  // Packed scenes keep a stable upright, so the built-in set's scenes are what they were.
  for (const PrimitiveObject& p : builtinPrimitives()) {
    SCOPED_TRACE(p.type);
    const RestingAnalysis a = restingPoses(p.mesh());
    EXPECT_GE(a.upright, 0) << lines(a);
  }
}

}  // namespace
}  // namespace graspldm_ros::sim
