// Procedural meshes for the renderer's tests and benchmark (icosphere, box, cylinder).
// Test support only: the project's object library lives elsewhere; these exist so the renderer
// can be checked against closed-form geometry without files or other libraries.
#ifndef GRASPLDM_ROS_TEST_SIM_TEST_MESHES_H
#define GRASPLDM_ROS_TEST_SIM_TEST_MESHES_H

#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "graspldm_ros/sim/depth_renderer.h"

namespace graspldm_ros::sim::testing {

struct Arrays {
  Eigen::Matrix3Xd vertices;
  Eigen::Matrix3Xi triangles;
};

inline Arrays toArrays(const std::vector<Eigen::Vector3d>& v, const std::vector<Eigen::Vector3i>& t) {
  Arrays a;
  a.vertices.resize(3, static_cast<Eigen::Index>(v.size()));
  a.triangles.resize(3, static_cast<Eigen::Index>(t.size()));
  for (std::size_t i = 0; i < v.size(); ++i) a.vertices.col(static_cast<Eigen::Index>(i)) = v[i];
  for (std::size_t i = 0; i < t.size(); ++i) a.triangles.col(static_cast<Eigen::Index>(i)) = t[i];
  return a;
}

/// Icosphere of 20·4^subdivisions triangles, vertices exactly on the sphere (outward winding).
inline Arrays icosphere(double radius, int subdivisions) {
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0},
                                    {0, -1, p}, {0, 1, p}, {0, -1, -p}, {0, 1, -p},
                                    {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
  for (auto& x : v) x.normalize();
  std::vector<Eigen::Vector3i> t = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const int index = static_cast<int>(v.size()) - 1;
      midpoint.emplace(key, index);
      return index;
    };
    std::vector<Eigen::Vector3i> next;
    next.reserve(t.size() * 4);
    for (const auto& f : t) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({f[1], bc, ab});
      next.push_back({f[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    t.swap(next);
  }
  for (auto& x : v) x *= radius;
  return toArrays(v, t);
}

/// Box centred at the origin with each face split into an n×n grid (12·n² triangles).
inline Arrays box(const Eigen::Vector3d& half_extents, int n) {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> t;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      const int u_axis = (axis + 1) % 3, w_axis = (axis + 2) % 3;
      const int base = static_cast<int>(v.size());
      for (int i = 0; i <= n; ++i) {
        for (int j = 0; j <= n; ++j) {
          Eigen::Vector3d p;
          p[axis] = sign * half_extents[axis];
          p[u_axis] = (2.0 * i / n - 1.0) * half_extents[u_axis];
          p[w_axis] = (2.0 * j / n - 1.0) * half_extents[w_axis];
          v.push_back(p);
        }
      }
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          const int a = base + i * (n + 1) + j, b = a + n + 1, c = b + 1, d = a + 1;
          if (sign > 0) {
            t.push_back({a, b, c});
            t.push_back({a, c, d});
          } else {
            t.push_back({a, c, b});
            t.push_back({a, d, c});
          }
        }
      }
    }
  }
  return toArrays(v, t);
}

/// Closed cylinder along z centred at the origin: `segments` around, `rings` bands along the side
/// (2·segments·rings side triangles + 2·segments cap triangles).
inline Arrays cylinder(double radius, double height, int segments, int rings) {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> t;
  for (int r = 0; r <= rings; ++r) {
    const double z = -height / 2.0 + height * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double a = 2.0 * M_PI * s / segments;
      v.push_back({radius * std::cos(a), radius * std::sin(a), z});
    }
  }
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const int a = r * segments + s, b = r * segments + (s + 1) % segments;
      const int c = b + segments, d = a + segments;
      t.push_back({a, b, c});
      t.push_back({a, c, d});
    }
  }
  const int bottom = static_cast<int>(v.size());
  v.push_back({0, 0, -height / 2.0});
  const int top = static_cast<int>(v.size());
  v.push_back({0, 0, height / 2.0});
  for (int s = 0; s < segments; ++s) {
    const int a = s, b = (s + 1) % segments;
    t.push_back({bottom, b, a});
    t.push_back({top, rings * segments + a, rings * segments + b});
  }
  return toArrays(v, t);
}

inline SceneMesh sceneMesh(std::int32_t id, const Eigen::Isometry3d& pose, const Arrays& arrays) {
  return SceneMesh{id, pose, arrays.vertices, arrays.triangles};
}

}  // namespace graspldm_ros::sim::testing

#endif  // GRASPLDM_ROS_TEST_SIM_TEST_MESHES_H
