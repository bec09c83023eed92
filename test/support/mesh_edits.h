// Edits that make a closed mesh into what scanners and exporters write (every triangle with its
// own vertex copies, several pieces in one file). For the mesh diagnosis and repair tests.
#pragma once

#include <Eigen/Core>

#include "graspldm_ros/core/mesh.h"

namespace graspldm_ros::test_support {

/// Each copy of a vertex is moved by `offset` · (face index mod 3) along x, so 0 gives exact
/// duplicates and a small offset near-duplicates.
inline core::Mesh unshared(const core::Mesh& mesh, double offset = 0.0) {
  const Eigen::Index n = mesh.triangles().cols();
  Eigen::Matrix3Xd v(3, 3 * n);
  Eigen::Matrix3Xi t(3, n);
  for (Eigen::Index f = 0; f < n; ++f) {
    for (int k = 0; k < 3; ++k) {
      v.col(3 * f + k) = mesh.vertices().col(mesh.triangles()(k, f));
      v(0, 3 * f + k) += offset * static_cast<double>(f % 3);
      t(k, f) = static_cast<int>(3 * f + k);
    }
  }
  return core::Mesh::fromArrays(v, t);
}

/// `a` and `b` in one mesh (two components).
inline core::Mesh concatenate(const core::Mesh& a, const core::Mesh& b) {
  Eigen::Matrix3Xd v(3, a.vertices().cols() + b.vertices().cols());
  v << a.vertices(), b.vertices();
  Eigen::Matrix3Xi t(3, a.triangles().cols() + b.triangles().cols());
  t << a.triangles(), (b.triangles().array() + static_cast<int>(a.vertices().cols())).matrix();
  return core::Mesh::fromArrays(v, t);
}

}  // namespace graspldm_ros::test_support
