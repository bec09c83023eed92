// Meshes with known geometry for the grasp quality tests and benchmark: an axis-aligned box,
// an icosphere and a UV sphere, each generated here so the expected answers are exact.
#pragma once

#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace graspldm_ros::quality::test {

struct TestMesh {
  Eigen::Matrix3Xd vertices;
  Eigen::Matrix3Xi triangles;
};

/// Box centred at the origin with half extents h, 12 triangles wound outwards.
inline TestMesh makeBox(const Eigen::Vector3d& h) {
  TestMesh m;
  m.vertices.resize(3, 8);
  for (int i = 0; i < 8; ++i) {
    m.vertices.col(i) << ((i & 1) ? h.x() : -h.x()), ((i & 2) ? h.y() : -h.y()),
        ((i & 4) ? h.z() : -h.z());
  }
  // Two triangles per face, counter-clockwise seen from outside.
  const int faces[12][3] = {{0, 2, 1}, {1, 2, 3},   // z−
                            {4, 5, 6}, {5, 7, 6},   // z+
                            {0, 1, 4}, {1, 5, 4},   // y−
                            {2, 6, 3}, {3, 6, 7},   // y+
                            {0, 4, 2}, {2, 4, 6},   // x−
                            {1, 3, 5}, {3, 7, 5}};  // x+
  m.triangles.resize(3, 12);
  for (int j = 0; j < 12; ++j) m.triangles.col(j) << faces[j][0], faces[j][1], faces[j][2];
  return m;
}

/// Icosahedron subdivided `levels` times and projected onto the sphere: 20·4^levels triangles.
inline TestMesh makeIcosphere(int levels, double radius) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<int, 3>> f = {
      {0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const int id = static_cast<int>(v.size()) - 1;
      mid.emplace(key, id);
      return id;
    };
    std::vector<std::array<int, 3>> g;
    g.reserve(f.size() * 4);
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f.swap(g);
  }
  TestMesh m;
  m.vertices.resize(3, static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) m.vertices.col(static_cast<Eigen::Index>(i)) = radius * v[i];
  m.triangles.resize(3, static_cast<Eigen::Index>(f.size()));
  for (std::size_t j = 0; j < f.size(); ++j) {
    m.triangles.col(static_cast<Eigen::Index>(j)) << f[j][0], f[j][1], f[j][2];
  }
  return m;
}

/// Latitude–longitude sphere: 2·slices·(stacks − 1) triangles (pole fans included), a harder
/// BVH case than the icosphere because of its long thin triangles near the poles.
inline TestMesh makeUvSphere(int stacks, int slices, double radius) {
  const double pi = 3.14159265358979323846;
  TestMesh m;
  const int rings = stacks - 1;  // rings of vertices between the poles
  m.vertices.resize(3, 2 + rings * slices);
  m.vertices.col(0) << 0, 0, radius;
  m.vertices.col(1) << 0, 0, -radius;
  for (int r = 0; r < rings; ++r) {
    const double phi = pi * (r + 1) / stacks;
    for (int s = 0; s < slices; ++s) {
      const double th = 2 * pi * s / slices;
      m.vertices.col(2 + r * slices + s) << radius * std::sin(phi) * std::cos(th),
          radius * std::sin(phi) * std::sin(th), radius * std::cos(phi);
    }
  }
  auto id = [&](int r, int s) { return 2 + r * slices + (s % slices); };
  std::vector<std::array<int, 3>> f;
  for (int s = 0; s < slices; ++s) {
    f.push_back({0, id(0, s), id(0, s + 1)});
    f.push_back({1, id(rings - 1, s + 1), id(rings - 1, s)});
  }
  for (int r = 0; r + 1 < rings; ++r) {
    for (int s = 0; s < slices; ++s) {
      f.push_back({id(r, s), id(r + 1, s), id(r + 1, s + 1)});
      f.push_back({id(r, s), id(r + 1, s + 1), id(r, s + 1)});
    }
  }
  m.triangles.resize(3, static_cast<Eigen::Index>(f.size()));
  for (std::size_t j = 0; j < f.size(); ++j) {
    m.triangles.col(static_cast<Eigen::Index>(j)) << f[j][0], f[j][1], f[j][2];
  }
  return m;
}

/// Reverses the winding of every other triangle: a mesh whose orientation cannot be trusted.
inline TestMesh scrambleOrientation(TestMesh m) {
  for (Eigen::Index j = 0; j < m.triangles.cols(); j += 2) std::swap(m.triangles(1, j), m.triangles(2, j));
  return m;
}

}  // namespace graspldm_ros::quality::test
