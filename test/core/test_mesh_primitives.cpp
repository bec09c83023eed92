// Every primitive is watertight and its mass properties converge to the closed-form values.
#include <gtest/gtest.h>

#include "graspldm_ros/core/mesh_primitives.h"

namespace gc = graspldm_ros::core;

TEST(MeshPrimitives, BoxIsClosedAndExact) {
  for (int n : {1, 3}) {
    const gc::Mesh box = gc::makeBox(Eigen::Vector3d(0.02, 0.03, 0.04), n);
    const gc::MeshCheck check = box.check();
    EXPECT_TRUE(check.closed) << check.describe();
    EXPECT_EQ(box.numTriangles(), static_cast<std::size_t>(12 * n * n));
    EXPECT_NEAR(box.volume(), 0.04 * 0.06 * 0.08, 1e-15);
    EXPECT_LT(box.centerOfMass().norm(), 1e-15);
    const double m = 1000.0 * box.volume();
    EXPECT_NEAR(box.inertia(1000.0)(0, 0), m * (0.06 * 0.06 + 0.08 * 0.08) / 12.0, 1e-12);
  }
}

TEST(MeshPrimitives, IcosphereApproachesTheBall) {
  const gc::Mesh sphere = gc::makeIcosphere(0.05, 4);
  EXPECT_TRUE(sphere.check().closed) << sphere.check().describe();
  EXPECT_EQ(sphere.numTriangles(), 20u * 256u);
  for (Eigen::Index i = 0; i < sphere.vertices().cols(); ++i) {
    EXPECT_NEAR(sphere.vertices().col(i).norm(), 0.05, 1e-15);
  }
  const double ball = 4.0 / 3.0 * M_PI * 0.05 * 0.05 * 0.05;
  EXPECT_NEAR(sphere.volume() / ball, 1.0, 0.005);  // inscribed polyhedron: slightly smaller
  EXPECT_LT(sphere.volume(), ball);
}

TEST(MeshPrimitives, UvSphereAndCylinderAreClosed) {
  const gc::Mesh uv = gc::makeUvSphere(0.03, 20, 40);
  EXPECT_TRUE(uv.check().closed) << uv.check().describe();
  EXPECT_NEAR(uv.volume() / (4.0 / 3.0 * M_PI * 0.03 * 0.03 * 0.03), 1.0, 0.02);
  const gc::Mesh cylinder = gc::makeCylinder(0.02, 0.1, 64, 3);
  EXPECT_TRUE(cylinder.check().closed) << cylinder.check().describe();
  EXPECT_NEAR(cylinder.volume() / (M_PI * 0.02 * 0.02 * 0.1), 1.0, 0.005);
  EXPECT_LT(cylinder.centerOfMass().norm(), 1e-12);
}

TEST(MeshPrimitives, BadParametersAreRejected) {
  EXPECT_THROW(gc::makeBox(Eigen::Vector3d(0.0, 1.0, 1.0)), gc::MeshError);
  EXPECT_THROW(gc::makeBox(Eigen::Vector3d(1.0, 1.0, 1.0), 0), gc::MeshError);
  EXPECT_THROW(gc::makeIcosphere(-1.0, 2), gc::MeshError);
  EXPECT_THROW(gc::makeCylinder(0.01, 0.1, 2), gc::MeshError);
  EXPECT_THROW(gc::makeUvSphere(0.01, 1, 8), gc::MeshError);
}
