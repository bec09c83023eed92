// Closed, outward-wound triangle meshes of primitive shapes, centred at the origin.
//
// The tests check geometry against closed-form answers with these, and the object library
// builds its families from them, so every generator returns a watertight core::Mesh (shared
// vertices, Mesh::check().closed) whose vertices lie exactly on the analytic surface.
#pragma once

#include <Eigen/Core>

#include "graspldm_ros/core/mesh.h"

namespace graspldm_ros {
namespace core {

/// Box with the given half extents; each face split into an n×n grid (12·n² triangles).
Mesh makeBox(const Eigen::Vector3d& half_extents, int subdivisions = 1);

/// Icosahedron subdivided `subdivisions` times, vertices on the sphere: 20·4^s triangles.
Mesh makeIcosphere(double radius, int subdivisions);

/// Latitude–longitude sphere, 2·slices·(stacks − 1) triangles; long thin triangles near the
/// poles make it a harder case than the icosphere for ray casting and rasterisation.
Mesh makeUvSphere(double radius, int stacks, int slices);

/// Cylinder along z: `segments` around, `rings` bands along the side, flat caps with a centre
/// vertex (2·segments·rings + 2·segments triangles).
Mesh makeCylinder(double radius, double height, int segments, int rings = 1);

}  // namespace core
}  // namespace graspldm_ros
