// Procedural meshes for the renderer's tests and benchmark, as the arrays sim::SceneMesh takes.
// The shapes come from core/mesh_primitives.h (closed, vertices on the analytic surface).
#ifndef GRASPLDM_ROS_TEST_SIM_TEST_MESHES_H
#define GRASPLDM_ROS_TEST_SIM_TEST_MESHES_H

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "graspldm_ros/core/mesh_primitives.h"
#include "graspldm_ros/sim/depth_renderer.h"

namespace graspldm_ros::sim::testing {

struct Arrays {
  Eigen::Matrix3Xd vertices;
  Eigen::Matrix3Xi triangles;
};

inline Arrays toArrays(const core::Mesh& mesh) { return {mesh.vertices(), mesh.triangles()}; }

inline Arrays icosphere(double radius, int subdivisions) {
  return toArrays(core::makeIcosphere(radius, subdivisions));
}

/// Box centred at the origin with each face split into an n×n grid (12·n² triangles).
inline Arrays box(const Eigen::Vector3d& half_extents, int n) {
  return toArrays(core::makeBox(half_extents, n));
}

/// Closed cylinder along z centred at the origin.
inline Arrays cylinder(double radius, double height, int segments, int rings) {
  return toArrays(core::makeCylinder(radius, height, segments, rings));
}

/// Pose at (x, y, z) turned by `yaw` about z, then tilted by `tilt` about the object's x.
inline Eigen::Isometry3d pose(double x, double y, double z, double yaw, double tilt = 0.0) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

inline SceneMesh sceneMesh(std::int32_t id, const Eigen::Isometry3d& pose, const Arrays& arrays) {
  return SceneMesh{id, pose, arrays.vertices, arrays.triangles};
}

}  // namespace graspldm_ros::sim::testing

#endif  // GRASPLDM_ROS_TEST_SIM_TEST_MESHES_H
