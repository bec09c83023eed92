// Meshes with known geometry for the grasp quality tests and benchmark, as the plain arrays the
// quality library takes. The shapes come from core/mesh_primitives.h.
#pragma once

#include <utility>

#include <Eigen/Core>

#include "graspldm_ros/core/mesh_primitives.h"

namespace graspldm_ros::quality::test {

struct TestMesh {
  Eigen::Matrix3Xd vertices;
  Eigen::Matrix3Xi triangles;
};

inline TestMesh fromMesh(const core::Mesh& mesh) { return {mesh.vertices(), mesh.triangles()}; }

/// Box centred at the origin with half extents h, 12 triangles wound outwards.
inline TestMesh makeBox(const Eigen::Vector3d& h) { return fromMesh(core::makeBox(h)); }

/// Icosahedron subdivided `levels` times: 20·4^levels triangles.
inline TestMesh makeIcosphere(int levels, double radius) {
  return fromMesh(core::makeIcosphere(radius, levels));
}

/// Latitude–longitude sphere (long thin triangles near the poles: a harder BVH case).
inline TestMesh makeUvSphere(int stacks, int slices, double radius) {
  return fromMesh(core::makeUvSphere(radius, stacks, slices));
}

/// Reverses the winding of every other triangle: a mesh whose orientation cannot be trusted.
inline TestMesh scrambleOrientation(TestMesh m) {
  for (Eigen::Index j = 0; j < m.triangles.cols(); j += 2)
    std::swap(m.triangles(1, j), m.triangles(2, j));
  return m;
}

}  // namespace graspldm_ros::quality::test
