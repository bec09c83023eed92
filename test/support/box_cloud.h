// Box-surface point clouds shared by the generator tests and bench_generator_service, so they all
// grasp the same object.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace graspldm_ros::test_support {

/// Surface points of an axis-aligned box with half extents h centred at c, spacing ≈ s. With
/// `skip_bottom` the −z face is left out: a box resting on the table never shows it.
inline Eigen::Matrix3Xf boxSurface(const Eigen::Vector3f& c, const Eigen::Vector3f& h, float s,
                                   bool skip_bottom = false) {
  std::vector<Eigen::Vector3f> pts;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;
    const int nu = static_cast<int>(std::ceil(2 * h(u) / s)),
              nw = static_cast<int>(std::ceil(2 * h(w) / s));
    for (int side = -1; side <= 1; side += 2) {
      if (skip_bottom && axis == 2 && side < 0) continue;
      for (int i = 0; i <= nu; ++i) {
        for (int j = 0; j <= nw; ++j) {
          Eigen::Vector3f p;
          p(axis) = side * h(axis);
          p(u) = -h(u) + 2 * h(u) * i / nu;
          p(w) = -h(w) + 2 * h(w) * j / nw;
          pts.push_back(c + p);
        }
      }
    }
  }
  Eigen::Matrix3Xf out(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = pts[i];
  return out;
}

/// The standard test object: visible faces of a 6 × 4 × 10 cm box standing at (0.1, 0.05) on the
/// table (≈ 1600 points, the size of a perception cluster), moved by `offset`.
inline Eigen::Matrix3Xf tableBoxCloud(const Eigen::Vector3f& offset = Eigen::Vector3f::Zero()) {
  Eigen::Matrix3Xf m = boxSurface(Eigen::Vector3f(0.1f, 0.05f, 0.05f),
                                  Eigen::Vector3f(0.03f, 0.02f, 0.05f), 0.004f, true);
  m.colwise() += offset;  // (c + p) + offset, the order the tests always used
  return m;
}

}  // namespace graspldm_ros::test_support
