#include "graspldm_ros/core/mesh_primitives.h"

#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

namespace graspldm_ros {
namespace core {
namespace {

using Triangles = std::vector<std::array<int, 3>>;

void requirePositive(double value, const char* what) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw MeshError(std::string("mesh primitive: ") + what + " must be positive and finite");
  }
}

/// Builds the Mesh, merging vertices with exactly equal positions (faces generated separately,
/// like the box's, share their edge vertices only after this).
Mesh assemble(const std::vector<Eigen::Vector3d>& vertices, const Triangles& triangles) {
  std::map<std::array<double, 3>, int> index_of;
  std::vector<int> remap(vertices.size());
  std::vector<Eigen::Vector3d> unique;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    const std::array<double, 3> key{vertices[i].x(), vertices[i].y(), vertices[i].z()};
    const auto inserted = index_of.emplace(key, static_cast<int>(unique.size()));
    if (inserted.second) unique.push_back(vertices[i]);
    remap[i] = inserted.first->second;
  }
  Eigen::Matrix3Xd v(3, static_cast<Eigen::Index>(unique.size()));
  for (std::size_t i = 0; i < unique.size(); ++i) v.col(static_cast<Eigen::Index>(i)) = unique[i];
  Eigen::Matrix3Xi t(3, static_cast<Eigen::Index>(triangles.size()));
  for (std::size_t j = 0; j < triangles.size(); ++j) {
    t.col(static_cast<Eigen::Index>(j)) << remap[triangles[j][0]], remap[triangles[j][1]],
        remap[triangles[j][2]];
  }
  return Mesh::fromArrays(v, t);
}

}  // namespace

Mesh makeBox(const Eigen::Vector3d& half_extents, int subdivisions) {
  for (int k = 0; k < 3; ++k) requirePositive(half_extents[k], "box half extent");
  if (subdivisions < 1) throw MeshError("mesh primitive: box subdivisions must be >= 1");
  const int n = subdivisions;
  std::vector<Eigen::Vector3d> v;
  Triangles t;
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
          // (u, w, axis) is right-handed, so a→b→c winds outwards on the + face.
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
  return assemble(v, t);
}

Mesh makeIcosphere(double radius, int subdivisions) {
  requirePositive(radius, "sphere radius");
  if (subdivisions < 0) throw MeshError("mesh primitive: icosphere subdivisions must be >= 0");
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0},
                                    {0, -1, p}, {0, 1, p}, {0, -1, -p}, {0, 1, -p},
                                    {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
  for (auto& x : v) x.normalize();
  Triangles t = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const int index = static_cast<int>(v.size()) - 1;
      midpoint.emplace(key, index);
      return index;
    };
    Triangles next;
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
  return assemble(v, t);
}

Mesh makeUvSphere(double radius, int stacks, int slices) {
  requirePositive(radius, "sphere radius");
  if (stacks < 2 || slices < 3)
    throw MeshError("mesh primitive: UV sphere needs stacks >= 2, slices >= 3");
  const int rings = stacks - 1;  // rings of vertices between the poles
  std::vector<Eigen::Vector3d> v = {{0, 0, radius}, {0, 0, -radius}};
  for (int r = 0; r < rings; ++r) {
    const double phi = M_PI * (r + 1) / stacks;
    for (int s = 0; s < slices; ++s) {
      const double theta = 2 * M_PI * s / slices;
      v.push_back({radius * std::sin(phi) * std::cos(theta),
                   radius * std::sin(phi) * std::sin(theta), radius * std::cos(phi)});
    }
  }
  auto id = [&](int r, int s) { return 2 + r * slices + (s % slices); };
  Triangles t;
  for (int s = 0; s < slices; ++s) {
    t.push_back({0, id(0, s), id(0, s + 1)});
    t.push_back({1, id(rings - 1, s + 1), id(rings - 1, s)});
  }
  for (int r = 0; r + 1 < rings; ++r) {
    for (int s = 0; s < slices; ++s) {
      t.push_back({id(r, s), id(r + 1, s), id(r + 1, s + 1)});
      t.push_back({id(r, s), id(r + 1, s + 1), id(r, s + 1)});
    }
  }
  return assemble(v, t);
}

Mesh makeCylinder(double radius, double height, int segments, int rings) {
  requirePositive(radius, "cylinder radius");
  requirePositive(height, "cylinder height");
  if (segments < 3 || rings < 1)
    throw MeshError("mesh primitive: cylinder needs segments >= 3, rings >= 1");
  std::vector<Eigen::Vector3d> v;
  Triangles t;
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
  return assemble(v, t);
}

}  // namespace core
}  // namespace graspldm_ros
