#include "graspldm_ros/core/mesh_diagnosis.h"

#include "graspldm_ros/core/quiet_stream.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include <libqhull_r/qhull_ra.h>

namespace graspldm_ros::core {
namespace {

/// Same bound as Mesh::check(): twice the area below this fraction of the longest edge squared.
constexpr double kDegenerateRelativeArea = 1e-10;
/// A table-top object larger than this is most likely in millimetres.
constexpr double kLargestPlausibleExtent = 2.0;
/// ... and one smaller than this most likely in a unit that is too big (or scaled twice).
constexpr double kSmallestPlausibleExtent = 0.005;

/// "1 flipped triangle", "3 flipped triangles".
std::string count(std::size_t n, const std::string& one, const std::string& many) {
  return std::to_string(n) + ' ' + (n == 1 ? one : many);
}

std::string percent(double share) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << 100.0 * share << " %";
  return s.str();
}

std::string number(double value) {
  std::ostringstream s;
  s.precision(4);
  s << value;
  return s.str();
}

using graspldm_ros::core::quietStream;

// C-style: qhull reports errors by longjmp, which must not cross C++ objects with destructors.
// Volume of the convex hull of `num_points` xyz points, 0 when qhull fails (flat, too few).
double hullVolume(double* points, int num_points) {
  if (num_points < 4) return 0.0;
  qhT qh_qh;
  qhT* qh = &qh_qh;
  FILE* err = quietStream();
  qh_zero(qh, err);
  char options[] = "qhull Qt FA";  // FA: compute the total area and volume
  double volume = 0.0;
  if (qh_new_qhull(qh, 3, num_points, points, False, options, nullptr, err) == 0) {
    volume = qh->totvol;
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  return volume;
}

}  // namespace

// kWeldRelativeTolerance: exports in single precision and scanners leave copies a rounding error
// apart, far below any real feature. A hash grid with cells of the tolerance's size, searching the
// 27 cells around each vertex.
std::vector<int> weldVertices(const Eigen::Matrix3Xd& v, double tolerance, std::size_t& merged) {
  struct CellHash {
    std::size_t operator()(const std::array<std::int64_t, 3>& c) const {
      return static_cast<std::size_t>(c[0] * 73856093 ^ c[1] * 19349663 ^ c[2] * 83492791);
    }
  };
  std::unordered_map<std::array<std::int64_t, 3>, std::vector<int>, CellHash> grid;
  std::vector<int> remap(static_cast<std::size_t>(v.cols()));
  std::vector<int> representatives;
  merged = 0;
  const double squared = tolerance * tolerance;
  for (Eigen::Index i = 0; i < v.cols(); ++i) {
    std::array<std::int64_t, 3> cell{};
    for (int k = 0; k < 3; ++k) {
      cell[static_cast<std::size_t>(k)] =
          tolerance > 0.0 ? static_cast<std::int64_t>(std::floor(v(k, i) / tolerance)) : 0;
    }
    int found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx) {
      for (int dy = -1; dy <= 1 && found < 0; ++dy) {
        for (int dz = -1; dz <= 1 && found < 0; ++dz) {
          const auto it = grid.find({cell[0] + dx, cell[1] + dy, cell[2] + dz});
          if (it == grid.end()) continue;
          for (const int r : it->second) {
            if ((v.col(r) - v.col(i)).squaredNorm() <= squared) {
              found = r;
              break;
            }
          }
        }
      }
    }
    if (found >= 0) {
      remap[static_cast<std::size_t>(i)] = remap[static_cast<std::size_t>(found)];
      ++merged;
    } else {
      remap[static_cast<std::size_t>(i)] = static_cast<int>(representatives.size());
      representatives.push_back(static_cast<int>(i));
      grid[cell].push_back(static_cast<int>(i));
    }
  }
  return remap;
}

namespace {

int findRoot(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    parent[static_cast<std::size_t>(i)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}

}  // namespace

const char* verdictName(MeshVerdict verdict) {
  switch (verdict) {
    case MeshVerdict::kOk:
      return "ok";
    case MeshVerdict::kRepairable:
      return "repairable";
    case MeshVerdict::kPhysicsOnly:
      return "physics-only";
    case MeshVerdict::kUnusable:
      return "unusable";
  }
  return "unknown";
}

MeshDiagnosis diagnose(const Mesh& mesh) {
  MeshDiagnosis d;
  d.num_vertices = mesh.numVertices();
  d.num_triangles = mesh.numTriangles();
  const Eigen::Matrix3Xd& vertices = mesh.vertices();
  const Eigen::AlignedBox3d box = mesh.boundingBox();
  if (!box.isEmpty()) d.extent = box.sizes();

  // Duplicated vertices split the surface along seams: each copy makes a boundary edge.
  d.weld_tolerance = kWeldRelativeTolerance * d.extent.norm();
  const std::vector<int> remap = weldVertices(vertices, d.weld_tolerance, d.duplicate_vertices);

  // Degenerate triangles carry no area and no normal; they break the edge pairing.
  std::vector<std::array<int, 3>> faces;
  for (Eigen::Index t = 0; t < mesh.triangles().cols(); ++t) {
    std::array<int, 3> f{};
    for (int k = 0; k < 3; ++k) {
      f[static_cast<std::size_t>(k)] =
          remap[static_cast<std::size_t>(mesh.triangles()(k, t))];  // welded indices
    }
    const Eigen::Vector3d a = vertices.col(mesh.triangles()(0, t));
    const Eigen::Vector3d b = vertices.col(mesh.triangles()(1, t));
    const Eigen::Vector3d c = vertices.col(mesh.triangles()(2, t));
    const double longest =
        std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    const bool repeated = f[0] == f[1] || f[1] == f[2] || f[2] == f[0];
    if (repeated || !((b - a).cross(c - a).norm() > kDegenerateRelativeArea * longest)) {
      ++d.degenerate_triangles;
    } else {
      faces.push_back(f);
    }
  }

  // Edge uses: boundary edges are holes, non-manifold edges (3+ triangles) have no inside.
  struct Use {
    int triangle;
    bool forward;  // traversed from the smaller to the larger vertex index
  };
  std::unordered_map<std::uint64_t, std::vector<Use>> edges;
  for (std::size_t t = 0; t < faces.size(); ++t) {
    for (std::size_t k = 0; k < 3; ++k) {
      const auto u = static_cast<std::uint64_t>(faces[t][k]);
      const auto w = static_cast<std::uint64_t>(faces[t][(k + 1) % 3]);
      edges[std::min(u, w) << 32 | std::max(u, w)].push_back({static_cast<int>(t), u < w});
    }
  }
  std::vector<int> parent(faces.size());
  std::iota(parent.begin(), parent.end(), 0);
  TriangleNeighbours neighbours(faces.size());  // (triangle, same dir)
  for (const auto& [key, uses] : edges) {
    if (uses.size() == 1) ++d.boundary_edges;
    if (uses.size() > 2) ++d.non_manifold_edges;
    for (std::size_t i = 1; i < uses.size(); ++i) {
      parent[static_cast<std::size_t>(findRoot(parent, uses[i].triangle))] =
          findRoot(parent, uses[0].triangle);
    }
    if (uses.size() == 2) {
      const bool same = uses[0].forward == uses[1].forward;
      neighbours[static_cast<std::size_t>(uses[0].triangle)].push_back({uses[1].triangle, same});
      neighbours[static_cast<std::size_t>(uses[1].triangle)].push_back({uses[0].triangle, same});
    }
  }
  d.watertight = !faces.empty() && d.boundary_edges == 0 && d.non_manifold_edges == 0;

  // Components and their share of the surface: a scan with floating specks, or two objects.
  std::vector<double> area(faces.size());
  std::unordered_map<int, double> component_area;
  double total_area = 0.0;
  // Welded positions: the representative of each vertex (first of its cluster).
  std::vector<int> representative(static_cast<std::size_t>(vertices.cols()), -1);
  for (Eigen::Index i = 0; i < vertices.cols(); ++i) {
    int& r = representative[static_cast<std::size_t>(remap[static_cast<std::size_t>(i)])];
    if (r < 0) r = static_cast<int>(i);
  }
  auto position = [&](int welded) {
    return vertices.col(representative[static_cast<std::size_t>(welded)]);
  };
  for (std::size_t t = 0; t < faces.size(); ++t) {
    const Eigen::Vector3d a = position(faces[t][0]);
    area[t] = 0.5 * (position(faces[t][1]) - a).cross(position(faces[t][2]) - a).norm();
    component_area[findRoot(parent, static_cast<int>(t))] += area[t];
    total_area += area[t];
  }
  d.components = component_area.size();
  for (const auto& [root, a] : component_area) {
    if (total_area > 0.0) {
      d.largest_component_area_share = std::max(d.largest_component_area_share, a / total_area);
    }
  }

  // Orientation: the minority of each patch counts as flipped.
  const std::vector<bool> flip = minorityOrientation(neighbours);
  d.flipped_triangles = static_cast<std::size_t>(std::count(flip.begin(), flip.end(), true));
  if (!faces.empty()) {
    d.flipped_share = static_cast<double>(d.flipped_triangles) / static_cast<double>(faces.size());
  }

  // Signed volume after the flips: negative means the consistent orientation faces inwards.
  const Eigen::Vector3d origin =
      box.isEmpty() ? Eigen::Vector3d(Eigen::Vector3d::Zero()) : Eigen::Vector3d(box.center());
  for (std::size_t t = 0; t < faces.size(); ++t) {
    const Eigen::Vector3d a = position(faces[t][0]) - origin;
    Eigen::Vector3d b = position(faces[t][1]) - origin;
    Eigen::Vector3d c = position(faces[t][2]) - origin;
    if (flip[t]) std::swap(b, c);
    d.signed_volume += a.dot(b.cross(c)) / 6.0;
  }
  d.inverted = d.watertight && d.signed_volume < 0.0;

  // The hull stands in for the solid when the surface does not enclose one.
  std::vector<double> points(static_cast<std::size_t>(3 * vertices.cols()));
  std::copy(vertices.data(), vertices.data() + points.size(), points.begin());
  d.hull_volume = hullVolume(points.data(), static_cast<int>(vertices.cols()));

  // Units: the pipeline takes metres; a mug in millimetres is 100 m tall.
  const double largest = d.extent.maxCoeff();
  if (largest > kLargestPlausibleExtent) {
    d.scale_warning = "scale 0.001? (largest extent " + number(largest) + " m: millimetres?)";
  } else if (d.num_triangles > 0 && largest < kSmallestPlausibleExtent) {
    d.scale_warning = "largest extent " + number(largest) +
                      " m is below 5 mm: wrong unit or scaled twice? (scale 1000?)";
  }

  if (faces.empty()) {
    d.verdict = MeshVerdict::kUnusable;
    d.reason = d.num_triangles == 0 ? "no triangles" : "every triangle is degenerate";
    return d;
  }
  if (!d.watertight) {
    d.verdict = MeshVerdict::kPhysicsOnly;
    d.reason = "not watertight (" + std::to_string(d.boundary_edges) + " boundary, " +
               std::to_string(d.non_manifold_edges) +
               " non-manifold edges): mass and inertia from the convex hull (" +
               number(d.hull_volume) + " m3), contacts from the convex decomposition";
    return d;
  }
  if (d.duplicate_vertices) {
    d.repairs.push_back("merge " +
                        count(d.duplicate_vertices, "duplicate vertex", "duplicate vertices"));
  }
  if (d.degenerate_triangles) {
    d.repairs.push_back(
        "drop " + count(d.degenerate_triangles, "degenerate triangle", "degenerate triangles"));
  }
  if (d.flipped_triangles) {
    d.repairs.push_back("reorient " +
                        count(d.flipped_triangles, "flipped triangle", "flipped triangles"));
  }
  if (d.inverted) d.repairs.push_back("flip the inverted mesh");
  if (d.repairs.empty()) {
    d.verdict = MeshVerdict::kOk;
    d.reason = "closed, consistently oriented outwards: exact mass properties";
  } else {
    d.verdict = MeshVerdict::kRepairable;
    d.reason = "closed after: ";
    for (std::size_t i = 0; i < d.repairs.size(); ++i) {
      d.reason += (i ? ", " : "") + d.repairs[i];
    }
  }
  return d;
}

std::vector<std::string> MeshDiagnosis::findings() const {
  std::vector<std::string> lines;
  lines.push_back("vertices: " + std::to_string(num_vertices) +
                  ", triangles: " + std::to_string(num_triangles));
  lines.push_back("duplicate vertices: " + std::to_string(duplicate_vertices) + " (within " +
                  number(weld_tolerance) + ")");
  lines.push_back("degenerate triangles: " + std::to_string(degenerate_triangles));
  lines.push_back("components: " + std::to_string(components) + ", the largest " +
                  percent(largest_component_area_share) + " of the area");
  lines.push_back("open edges: " + std::to_string(boundary_edges) + " boundary, " +
                  std::to_string(non_manifold_edges) + " non-manifold");
  lines.push_back(std::string("watertight: ") + (watertight ? "yes" : "no"));
  lines.push_back("flipped faces: " + std::to_string(flipped_triangles) + " (" +
                  percent(flipped_share) + ")");
  lines.push_back("signed volume: " + number(signed_volume) + " m3" +
                  (inverted ? " (negative: inverted)" : ""));
  lines.push_back("convex hull volume: " + number(hull_volume) + " m3");
  lines.push_back("extent: " + number(extent.x()) + " x " + number(extent.y()) + " x " +
                  number(extent.z()) + " m" + (scale_warning.empty() ? "" : ": " + scale_warning));
  lines.push_back(std::string("verdict: ") + verdictName(verdict) + ": " + reason);
  return lines;
}

std::vector<bool> minorityOrientation(const TriangleNeighbours& neighbours) {
  std::vector<int> side(neighbours.size(), -1);  // 0/1 relative to the patch's first triangle
  std::vector<bool> flip(neighbours.size(), false);
  for (std::size_t start = 0; start < neighbours.size(); ++start) {
    if (side[start] >= 0) continue;
    std::vector<std::size_t> patch{start};
    std::deque<std::size_t> queue{start};
    side[start] = 0;
    while (!queue.empty()) {
      const std::size_t t = queue.front();
      queue.pop_front();
      for (const auto& [other, same] : neighbours[t]) {
        const auto o = static_cast<std::size_t>(other);
        if (side[o] >= 0) continue;  // a conflict here means a non-orientable patch
        side[o] = same ? 1 - side[t] : side[t];
        patch.push_back(o);
        queue.push_back(o);
      }
    }
    const auto ones = static_cast<std::size_t>(
        std::count_if(patch.begin(), patch.end(), [&](std::size_t t) { return side[t] == 1; }));
    const int minority = 2 * ones > patch.size() ? 0 : 1;
    for (const std::size_t t : patch) flip[t] = side[t] == minority;
  }
  return flip;
}

}  // namespace graspldm_ros::core
